#include "platform/cpu_features.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace synet {
namespace {

constexpr IsaLevel kAllIsas[] = {IsaLevel::kScalar, IsaLevel::kAvx2, IsaLevel::kAvx512,
                                 IsaLevel::kNeon};

TEST(CpuFeatures, IsaNamesRoundTrip) {
  for (IsaLevel isa : kAllIsas) {
    IsaLevel back = IsaLevel::kScalar;
    ASSERT_TRUE(isa_from_name(isa_name(isa), &back)) << isa_name(isa);
    EXPECT_EQ(back, isa);
  }
  IsaLevel upper = IsaLevel::kScalar;
  EXPECT_TRUE(isa_from_name("AVX512", &upper));  // env values are often typed in caps
  EXPECT_EQ(upper, IsaLevel::kAvx512);
}

TEST(CpuFeatures, IsaFromNameRejectsJunk) {
  for (const char* junk : {"", "avx", "avx5120", "avx-512", " avx2", "neon ", "sse4", "auto",
                           "scalar\n", "neondot"}) {
    IsaLevel out = IsaLevel::kAvx2;
    EXPECT_FALSE(isa_from_name(junk, &out)) << "'" << junk << "'";
    EXPECT_EQ(out, IsaLevel::kAvx2) << "output must be untouched on failure";
  }
}

TEST(CpuFeatures, DetectedFlagsAreConsistent) {
  const CpuFeatures& f = cpu_features();
  // Sub-features only count together with their base extension.
  EXPECT_TRUE(!f.has_avx512_vnni || f.has_avx512f);
  EXPECT_TRUE(!f.has_neon_dotprod || f.has_neon);
  // One architecture per binary.
#if defined(__x86_64__) || defined(__i386__)
  EXPECT_FALSE(f.has_neon);
  EXPECT_FALSE(f.has_neon_dotprod);
#elif defined(__aarch64__)
  EXPECT_TRUE(f.has_neon) << "every aarch64 Linux CPU has Advanced SIMD";
  EXPECT_FALSE(f.has_avx2 || f.has_fma || f.has_avx512f || f.has_avx_vnni);
#endif
  const IsaLevel best = best_isa(f);
  EXPECT_TRUE(isa_supported(best, f));
  EXPECT_TRUE(isa_supported(IsaLevel::kScalar, f));
  // A machine that runs the avx512 set can also be forced down to avx2.
  EXPECT_TRUE(!isa_supported(IsaLevel::kAvx512, f) || isa_supported(IsaLevel::kAvx2, f));
  // Nothing better than `best` is supported.
  EXPECT_TRUE(best != IsaLevel::kAvx2 || !isa_supported(IsaLevel::kAvx512, f));
  if (best == IsaLevel::kScalar) {
    for (IsaLevel isa : kAllIsas) {
      EXPECT_TRUE(isa == IsaLevel::kScalar || !isa_supported(isa, f)) << isa_name(isa);
    }
  }
}

TEST(CpuFeatures, SupportRulesOnFabricatedCpus) {
  CpuFeatures none;
  EXPECT_EQ(best_isa(none), IsaLevel::kScalar);

  CpuFeatures avx2_no_fma;
  avx2_no_fma.has_avx2 = true;
  EXPECT_FALSE(isa_supported(IsaLevel::kAvx2, avx2_no_fma)) << "the avx2 set is built with -mfma";

  CpuFeatures avx512 = avx2_no_fma;
  avx512.has_fma = true;
  EXPECT_EQ(best_isa(avx512), IsaLevel::kAvx2);
  avx512.has_avx512f = avx512.has_avx512bw = avx512.has_avx512vl = true;
  EXPECT_EQ(best_isa(avx512), IsaLevel::kAvx2) << "DQ missing";
  avx512.has_avx512dq = true;
  EXPECT_EQ(best_isa(avx512), IsaLevel::kAvx512);
  EXPECT_FALSE(isa_supported(IsaLevel::kNeon, avx512));

  CpuFeatures neon;
  neon.has_neon = true;
  EXPECT_EQ(best_isa(neon), IsaLevel::kNeon);
  EXPECT_FALSE(isa_supported(IsaLevel::kAvx2, neon));
}

TEST(CpuFeatures, ResolveIsaPrecedenceAndErrors) {
  CpuFeatures avx2;
  avx2.has_avx2 = avx2.has_fma = true;
  IsaLevel out = IsaLevel::kScalar;
  std::string err;

  EXPECT_TRUE(resolve_isa("", nullptr, avx2, &out, &err));
  EXPECT_EQ(out, IsaLevel::kAvx2);
  EXPECT_TRUE(resolve_isa("", "", avx2, &out, &err));
  EXPECT_EQ(out, IsaLevel::kAvx2);
  EXPECT_TRUE(resolve_isa("", "scalar", avx2, &out, &err));
  EXPECT_EQ(out, IsaLevel::kScalar);
  EXPECT_TRUE(resolve_isa("auto", "scalar", avx2, &out, &err)) << "the option wins over the env";
  EXPECT_EQ(out, IsaLevel::kAvx2);
  EXPECT_TRUE(resolve_isa("scalar", "avx2", avx2, &out, &err));
  EXPECT_EQ(out, IsaLevel::kScalar);

  out = IsaLevel::kNeon;
  EXPECT_FALSE(resolve_isa("", "avx512", avx2, &out, &err)) << "never silently falls back";
  EXPECT_NE(err.find("SYNET_ISA"), std::string::npos) << err;
  EXPECT_NE(err.find("not supported"), std::string::npos) << err;
  EXPECT_EQ(out, IsaLevel::kNeon);
  EXPECT_FALSE(resolve_isa("fast", nullptr, avx2, &out, &err));
  EXPECT_NE(err.find("'fast'"), std::string::npos) << err;
  EXPECT_FALSE(resolve_isa("neon", nullptr, avx2, &out, nullptr));
}

TEST(CpuFeatures, DetectionRunsOnceAcrossThreads) {
  std::vector<const CpuFeatures*> seen(4, nullptr);
  std::vector<std::thread> threads;
  for (size_t i = 0; i < seen.size(); ++i) {
    threads.emplace_back([&seen, i] { seen[i] = &cpu_features(); });
  }
  for (auto& t : threads) t.join();
  for (const CpuFeatures* p : seen) EXPECT_EQ(p, &cpu_features());
}

TEST(CpuFeatures, CacheSizesAreSensible) {
  const CpuFeatures& f = cpu_features();
  EXPECT_GE(f.l1d_bytes, size_t{4} * 1024);
  EXPECT_LE(f.l1d_bytes, f.l2_bytes);
  EXPECT_LE(f.l2_bytes, f.l3_bytes);
  EXPECT_LE(f.l3_bytes, size_t{4} * 1024 * 1024 * 1024);
}

TEST(CpuFeatures, SummaryNamesIsaAndCaches) {
  const CpuFeatures& f = cpu_features();
  const std::string s = f.summary();
  std::cout << "[ cpu      ] " << s << "\n";
  RecordProperty("cpu_summary", s);
  EXPECT_EQ(s.rfind(isa_name(best_isa(f)), 0), 0u) << s;
  EXPECT_NE(s.find("L1d "), std::string::npos) << s;
  EXPECT_NE(s.find("L3 "), std::string::npos) << s;

  CpuFeatures fake;
  fake.has_avx2 = fake.has_fma = fake.has_avx512f = fake.has_avx512bw = true;
  fake.has_avx512vl = fake.has_avx512dq = fake.has_avx512_vnni = true;
  fake.l1d_bytes = 48 * 1024;
  fake.l2_bytes = 1024 * 1024;
  fake.l3_bytes = 32 * 1024 * 1024;
  EXPECT_EQ(fake.summary(), "avx512 (vnni), L1d 48 KiB, L2 1 MiB, L3 32 MiB");
}

// The aarch64 CI script runs under qemu with and without dotprod and says
// what it expects here, e.g. SYNET_TEST_EXPECT_ISA="neon (dotprod)".
TEST(CpuFeatures, MatchesExpectationFromEnvironment) {
  // The aarch64 script sets SYNET_TEST_EXPECT_ISA ("neon (dotprod)" / "neon");
  // elsewhere the summary must at least agree with best_isa().
  const char* expect = std::getenv("SYNET_TEST_EXPECT_ISA");
  const std::string s = cpu_features().summary();
  if (expect != nullptr && expect[0] != '\0') {
    EXPECT_EQ(s.substr(0, s.find(',')), expect) << s;
  } else {
    EXPECT_EQ(s.rfind(isa_name(best_isa(cpu_features())), 0), 0u) << s;
  }
}

TEST(CpuFeatures, ParseCacheSize) {
  using cpu_detail::parse_cache_size;
  EXPECT_EQ(parse_cache_size("48K"), size_t{48} * 1024);
  EXPECT_EQ(parse_cache_size("1024K\n"), size_t{1024} * 1024);
  EXPECT_EQ(parse_cache_size("32M"), size_t{32} * 1024 * 1024);
  EXPECT_EQ(parse_cache_size("65536"), size_t{65536});
  for (const char* junk : {"", "K", "0K", "12Q", "12KB", "-4K", "4 K", "\n"}) {
    EXPECT_EQ(parse_cache_size(junk), 0u) << "'" << junk << "'";
  }
}

class SysfsCacheTree : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("synet_cache_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  void add(int index, const char* level, const char* type, const char* size) {
    const auto d = dir_ / ("index" + std::to_string(index));
    std::filesystem::create_directories(d);
    std::ofstream(d / "level") << level << "\n";
    std::ofstream(d / "type") << type << "\n";
    std::ofstream(d / "size") << size << "\n";
  }
  std::filesystem::path dir_;
};

TEST_F(SysfsCacheTree, ReadsZen5Layout) {
  add(0, "1", "Data", "48K");
  add(1, "1", "Instruction", "32K");
  add(2, "2", "Unified", "1024K");
  add(3, "3", "Unified", "32768K");
  CpuFeatures f;
  ASSERT_TRUE(cpu_detail::read_sysfs_cache_sizes(dir_.string(), &f));
  EXPECT_EQ(f.l1d_bytes, size_t{48} * 1024);
  EXPECT_EQ(f.l2_bytes, size_t{1024} * 1024);
  EXPECT_EQ(f.l3_bytes, size_t{32} * 1024 * 1024);
}

TEST_F(SysfsCacheTree, NoL3MeansL2IsTheLastLevel) {
  add(0, "1", "Instruction", "32K");  // order in sysfs is not guaranteed
  add(1, "1", "Data", "32K");
  add(2, "2", "Unified", "512K");
  CpuFeatures f;
  ASSERT_TRUE(cpu_detail::read_sysfs_cache_sizes(dir_.string(), &f));
  EXPECT_EQ(f.l1d_bytes, size_t{32} * 1024);
  EXPECT_EQ(f.l2_bytes, size_t{512} * 1024);
  EXPECT_EQ(f.l3_bytes, size_t{512} * 1024);
}

TEST_F(SysfsCacheTree, MissingOrBrokenTreeKeepsDefaults) {
  CpuFeatures f;
  const CpuFeatures defaults;
  EXPECT_FALSE(cpu_detail::read_sysfs_cache_sizes(dir_.string(), &f));
  EXPECT_FALSE(cpu_detail::read_sysfs_cache_sizes((dir_ / "absent").string(), &f));
  add(0, "1", "Data", "lots");
  EXPECT_FALSE(cpu_detail::read_sysfs_cache_sizes(dir_.string(), &f));
  EXPECT_EQ(f.l1d_bytes, defaults.l1d_bytes);
  EXPECT_EQ(f.l2_bytes, defaults.l2_bytes);
  EXPECT_EQ(f.l3_bytes, defaults.l3_bytes);
}

// The kernel applies the same cpuid + XCR0 rules when it prints flags, so
// both views must agree. Absent under some sandboxes and emulators: skip.
std::set<std::string> proc_cpuinfo_flags(const char* key) {
  std::set<std::string> flags;
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key, 0) != 0) continue;
    const size_t colon = line.find(':');
    if (colon == std::string::npos) continue;
    std::istringstream words(line.substr(colon + 1));
    std::string w;
    while (words >> w) flags.insert(w);
    break;  // cpu0 is enough
  }
  return flags;
}

TEST(CpuFeatures, AgreesWithProcCpuinfo) {
  const CpuFeatures& f = cpu_features();
#if defined(__x86_64__) || defined(__i386__)
  const auto flags = proc_cpuinfo_flags("flags");
  if (flags.empty()) GTEST_SKIP() << "/proc/cpuinfo has no flags line";
  const std::pair<const char*, bool> checks[] = {
      {"avx2", f.has_avx2},         {"fma", f.has_fma},
      {"avx512f", f.has_avx512f},   {"avx512bw", f.has_avx512bw},
      {"avx512vl", f.has_avx512vl}, {"avx512dq", f.has_avx512dq},
      {"avx512_vnni", f.has_avx512_vnni}, {"avx_vnni", f.has_avx_vnni},
  };
#elif defined(__aarch64__)
  const auto flags = proc_cpuinfo_flags("Features");
  // qemu-user shows the host's /proc/cpuinfo, which has no aarch64 Features line.
  if (flags.empty()) GTEST_SKIP() << "/proc/cpuinfo has no Features line (qemu-user?)";
  const std::pair<const char*, bool> checks[] = {
      {"asimd", f.has_neon},
      {"asimddp", f.has_neon_dotprod},
  };
#else
  GTEST_SKIP() << "no feature detection on this architecture";
  const std::pair<const char*, bool> checks[] = {{"", false}};
  const std::set<std::string> flags;
#endif
  for (const auto& [name, detected] : checks) {
    EXPECT_EQ(flags.count(name) == 1, detected) << name;
  }
}

}  // namespace
}  // namespace synet
