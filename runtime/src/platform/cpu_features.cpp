#include "platform/cpu_features.h"

#include <cstdio>
#include <string>

#if defined(__x86_64__) || defined(__i386__)
#include <cpuid.h>
#define SYNET_CPU_X86 1
#elif defined(__aarch64__)
#include <sys/auxv.h>
#define SYNET_CPU_AARCH64 1
#endif

namespace synet {

namespace {

constexpr size_t kKiB = 1024;
constexpr size_t kMiB = 1024 * 1024;

char lower(char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; }

bool equals_nocase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (lower(a[i]) != lower(b[i])) return false;
  }
  return true;
}

// Whole small file (sysfs values are one short line); empty when unreadable.
std::string read_small_file(const std::string& path) {
  std::string out;
  std::FILE* fp = std::fopen(path.c_str(), "rb");
  if (fp == nullptr) return out;
  char buf[128];
  size_t n = std::fread(buf, 1, sizeof(buf), fp);
  std::fclose(fp);
  out.assign(buf, n);
  return out;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ' || s.back() == '\r' || s.back() == '\t')) {
    s.remove_suffix(1);
  }
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  return s;
}

// A CPU without an L3 (many Cortex-A parts) reports an L2 and nothing above
// it; its last level is then the L2, and blocking for a default 8 MiB L3
// would overflow it.
void make_levels_consistent(bool have_l2, bool have_l3, CpuFeatures* f) {
  if (have_l2 && !have_l3) f->l3_bytes = f->l2_bytes;
  if (f->l2_bytes < f->l1d_bytes) f->l2_bytes = f->l1d_bytes;
  if (f->l3_bytes < f->l2_bytes) f->l3_bytes = f->l2_bytes;
}

#if defined(SYNET_CPU_X86)

// XCR0 says which register state the OS saves on a context switch. An
// extension whose state it does not save (old kernel, hypervisor masking,
// `noxsave`) must count as absent even when cpuid advertises it: its first
// instruction would fault, or its registers would be corrupted by a switch.
uint64_t read_xcr0() {
  uint32_t eax = 0, edx = 0;
  // Raw opcode form of xgetbv: needs no -mxsave on this baseline-flags file.
  __asm__ volatile(".byte 0x0f, 0x01, 0xd0" : "=a"(eax), "=d"(edx) : "c"(0));
  return (static_cast<uint64_t>(edx) << 32) | eax;
}

// Deterministic cache parameters: Intel leaf 4, AMD leaf 0x8000001D; both
// use the same register layout. Only used when sysfs has no cache info
// (containers, sandboxes).
bool read_cpuid_deterministic_caches(unsigned leaf, CpuFeatures* f) {
  unsigned a = 0, b = 0, c = 0, d = 0;
  bool found = false, have_l2 = false, have_l3 = false;
  for (unsigned sub = 0; sub < 16; ++sub) {
    if (!__get_cpuid_count(leaf, sub, &a, &b, &c, &d)) break;
    const unsigned type = a & 0x1f;  // 0 none (end), 1 data, 2 instruction, 3 unified
    if (type == 0) break;
    if (type == 2) continue;
    const unsigned level = (a >> 5) & 0x7;
    const size_t ways = ((b >> 22) & 0x3ff) + 1;
    const size_t partitions = ((b >> 12) & 0x3ff) + 1;
    const size_t line = (b & 0xfff) + 1;
    const size_t sets = static_cast<size_t>(c) + 1;
    const size_t bytes = ways * partitions * line * sets;
    if (level == 1) {
      f->l1d_bytes = bytes;
    } else if (level == 2) {
      f->l2_bytes = bytes;
      have_l2 = true;
    } else if (level == 3) {
      f->l3_bytes = bytes;
      have_l3 = true;
    } else {
      continue;
    }
    found = true;
  }
  if (found) make_levels_consistent(have_l2, have_l3, f);
  return found;
}

// AMD's older cache leaves (0x80000005 L1, 0x80000006 L2/L3). Hypervisors
// and sandboxes often zero 0x8000001D but still pass these through.
bool read_cpuid_amd_legacy_caches(CpuFeatures* f) {
  unsigned a = 0, b = 0, c = 0, d = 0;
  if (!__get_cpuid(0x80000000, &a, &b, &c, &d) || a < 0x80000006) return false;
  bool found = false;
  if (__get_cpuid(0x80000005, &a, &b, &c, &d) && (c >> 24) != 0) {
    f->l1d_bytes = static_cast<size_t>(c >> 24) * kKiB;  // ecx[31:24]: L1d KiB
    found = true;
  }
  bool have_l2 = false, have_l3 = false;
  if (__get_cpuid(0x80000006, &a, &b, &c, &d)) {
    if ((c >> 16) != 0) {
      f->l2_bytes = static_cast<size_t>(c >> 16) * kKiB;  // ecx[31:16]: L2 KiB
      have_l2 = found = true;
    }
    if ((d >> 18) != 0) {
      f->l3_bytes = static_cast<size_t>(d >> 18) * 512 * kKiB;  // edx[31:18]: L3 in 512 KiB
      have_l3 = found = true;
    }
  }
  if (found) make_levels_consistent(have_l2, have_l3, f);
  return found;
}

bool read_cpuid_cache_sizes(CpuFeatures* f) {
  unsigned a = 0, b = 0, c = 0, d = 0;
  if (!__get_cpuid(0, &a, &b, &c, &d)) return false;
  const bool amd = (b == 0x68747541 /* "Auth" */) || (b == 0x6f677948 /* "Hygo" */);
  if (!amd) return read_cpuid_deterministic_caches(4, f);
  // Leaf 0x8000001D exists only with TopologyExtensions (0x80000001 ecx bit 22).
  if (__get_cpuid(0x80000001, &a, &b, &c, &d) && (c & (1u << 22)) &&
      read_cpuid_deterministic_caches(0x8000001D, f)) {
    return true;
  }
  return read_cpuid_amd_legacy_caches(f);
}

void detect_isa(CpuFeatures* f) {
  unsigned a = 0, b = 0, c = 0, d = 0;
  if (!__get_cpuid(1, &a, &b, &c, &d)) return;
  const bool osxsave = (c & (1u << 27)) != 0;
  const bool avx = (c & (1u << 28)) != 0;
  const bool fma = (c & (1u << 12)) != 0;
  if (!osxsave || !avx) return;  // no AVX at all: scalar only
  const uint64_t xcr0 = read_xcr0();
  // Bits 1, 2: SSE and AVX (YMM upper halves) state.
  const bool os_avx = (xcr0 & 0x6) == 0x6;
  // Bits 5, 6, 7: opmask, ZMM0-15 upper halves, ZMM16-31.
  const bool os_avx512 = os_avx && (xcr0 & 0xe0) == 0xe0;
  if (!os_avx) return;
  f->has_fma = fma;

  if (!__get_cpuid_count(7, 0, &a, &b, &c, &d)) return;
  const unsigned max_sub7 = a;
  f->has_avx2 = (b & (1u << 5)) != 0;
  if (os_avx512) {
    f->has_avx512f = (b & (1u << 16)) != 0;
    f->has_avx512dq = (b & (1u << 17)) != 0;
    f->has_avx512bw = (b & (1u << 30)) != 0;
    f->has_avx512vl = (b & (1u << 31)) != 0;
    f->has_avx512_vnni = f->has_avx512f && (c & (1u << 11)) != 0;
  }
  if (max_sub7 >= 1 && __get_cpuid_count(7, 1, &a, &b, &c, &d)) {
    f->has_avx_vnni = (a & (1u << 4)) != 0;
  }
}

#elif defined(SYNET_CPU_AARCH64)

// Fallbacks for old kernel headers; values are the Linux ABI.
#ifndef HWCAP_ASIMD
#define HWCAP_ASIMD (1UL << 1)
#endif
#ifndef HWCAP_ASIMDDP
#define HWCAP_ASIMDDP (1UL << 20)
#endif

void detect_isa(CpuFeatures* f) {
  const unsigned long hwcap = getauxval(AT_HWCAP);
  f->has_neon = (hwcap & HWCAP_ASIMD) != 0;
  f->has_neon_dotprod = f->has_neon && (hwcap & HWCAP_ASIMDDP) != 0;
}

#else

void detect_isa(CpuFeatures*) {}

#endif

CpuFeatures detect() {
  CpuFeatures f;
  detect_isa(&f);
  if (!cpu_detail::read_sysfs_cache_sizes("/sys/devices/system/cpu/cpu0/cache", &f)) {
#if defined(SYNET_CPU_X86)
    read_cpuid_cache_sizes(&f);
#endif
  }
  return f;
}

std::string format_bytes(size_t bytes) {
  char buf[32];
  if (bytes >= kMiB && bytes % kMiB == 0) {
    std::snprintf(buf, sizeof(buf), "%zu MiB", bytes / kMiB);
  } else if (bytes >= kMiB) {
    std::snprintf(buf, sizeof(buf), "%.1f MiB", static_cast<double>(bytes) / static_cast<double>(kMiB));
  } else {
    std::snprintf(buf, sizeof(buf), "%zu KiB", bytes / kKiB);
  }
  return buf;
}

}  // namespace

namespace cpu_detail {

size_t parse_cache_size(std::string_view text) {
  text = trim(text);
  size_t value = 0;
  size_t i = 0;
  for (; i < text.size() && text[i] >= '0' && text[i] <= '9'; ++i) {
    if (value > (static_cast<size_t>(1) << 40)) return 0;  // absurd: reject before overflow
    value = value * 10 + static_cast<size_t>(text[i] - '0');
  }
  if (i == 0 || value == 0) return 0;
  std::string_view suffix = text.substr(i);
  if (suffix.empty()) return value;  // plain bytes
  if (suffix.size() != 1) return 0;
  switch (lower(suffix[0])) {
    case 'k': return value * kKiB;
    case 'm': return value * kMiB;
    case 'g': return value * 1024 * kMiB;
    default: return 0;
  }
}

bool read_sysfs_cache_sizes(const std::string& cache_dir, CpuFeatures* f) {
  bool found = false, have_l2 = false, have_l3 = false;
  // index numbering is dense in practice, but skipping a hole costs nothing.
  for (int idx = 0; idx < 16; ++idx) {
    const std::string base = cache_dir + "/index" + std::to_string(idx) + "/";
    const std::string level_text = read_small_file(base + "level");
    if (level_text.empty()) continue;
    const std::string type_text = read_small_file(base + "type");
    const std::string_view type = trim(type_text);
    const size_t bytes = parse_cache_size(read_small_file(base + "size"));
    if (bytes == 0 || type == "Instruction") continue;
    const std::string_view level = trim(level_text);
    if (level == "1") {
      f->l1d_bytes = bytes;
    } else if (level == "2") {
      f->l2_bytes = bytes;
      have_l2 = true;
    } else if (level == "3") {
      f->l3_bytes = bytes;
      have_l3 = true;
    } else {
      continue;  // L4 / eDRAM: not used for blocking
    }
    found = true;
  }
  if (found) make_levels_consistent(have_l2, have_l3, f);
  return found;
}

}  // namespace cpu_detail

const char* isa_name(IsaLevel isa) {
  switch (isa) {
    case IsaLevel::kScalar: return "scalar";
    case IsaLevel::kAvx2: return "avx2";
    case IsaLevel::kAvx512: return "avx512";
    case IsaLevel::kNeon: return "neon";
  }
  return "unknown";
}

bool isa_from_name(std::string_view name, IsaLevel* out) {
  for (IsaLevel isa : {IsaLevel::kScalar, IsaLevel::kAvx2, IsaLevel::kAvx512, IsaLevel::kNeon}) {
    if (equals_nocase(name, isa_name(isa))) {
      if (out != nullptr) *out = isa;
      return true;
    }
  }
  return false;
}

bool isa_supported(IsaLevel isa, const CpuFeatures& f) {
  switch (isa) {
    case IsaLevel::kScalar: return true;
    case IsaLevel::kAvx2: return f.has_avx2 && f.has_fma;
    // The avx512 kernel files are also built with -mavx2 -mfma, so the
    // compiler may emit those anywhere in them: require them too.
    case IsaLevel::kAvx512:
      return f.has_avx512f && f.has_avx512bw && f.has_avx512vl && f.has_avx512dq && f.has_avx2 &&
             f.has_fma;
    case IsaLevel::kNeon: return f.has_neon;
  }
  return false;
}

IsaLevel best_isa(const CpuFeatures& f) {
  if (isa_supported(IsaLevel::kAvx512, f)) return IsaLevel::kAvx512;
  if (isa_supported(IsaLevel::kAvx2, f)) return IsaLevel::kAvx2;
  if (isa_supported(IsaLevel::kNeon, f)) return IsaLevel::kNeon;
  return IsaLevel::kScalar;
}

bool resolve_isa(std::string_view requested, const char* env_value, const CpuFeatures& f,
                 IsaLevel* out, std::string* error) {
  std::string_view name = requested;
  const char* source = "SessionOptions::isa";
  if (name.empty() && env_value != nullptr && env_value[0] != '\0') {
    name = env_value;
    source = "SYNET_ISA";
  }
  if (name.empty() || equals_nocase(name, "auto")) {
    *out = best_isa(f);
    return true;
  }
  IsaLevel isa = IsaLevel::kScalar;
  if (!isa_from_name(name, &isa)) {
    if (error != nullptr) {
      *error = std::string(source) + "='" + std::string(name) +
               "' is not a kernel set (expected auto, scalar, avx2, avx512 or neon)";
    }
    return false;
  }
  if (!isa_supported(isa, f)) {
    if (error != nullptr) {
      *error = std::string(source) + "=" + isa_name(isa) + " is not supported by this CPU (best: " +
               isa_name(best_isa(f)) + ")";
    }
    return false;
  }
  *out = isa;
  return true;
}

std::string CpuFeatures::summary() const {
  const IsaLevel isa = best_isa(*this);
  std::string s = isa_name(isa);
  if (isa == IsaLevel::kAvx512 && has_avx512_vnni) s += " (vnni)";
  if (isa == IsaLevel::kAvx2 && has_avx_vnni) s += " (avx-vnni)";
  if (isa == IsaLevel::kNeon && has_neon_dotprod) s += " (dotprod)";
  s += ", L1d " + format_bytes(l1d_bytes) + ", L2 " + format_bytes(l2_bytes) + ", L3 " +
       format_bytes(l3_bytes);
  return s;
}

const CpuFeatures& cpu_features() {
  // C++11 guarantees one thread runs detect() and the others wait for it.
  static const CpuFeatures features = detect();
  return features;
}

}  // namespace synet
