#include "npy.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

namespace synet {
namespace {

// Builds a file image from a header text exactly as numpy lays it out.
std::vector<std::byte> npy_bytes(int major, std::string header, const void* data, size_t n,
                                 bool pad = true) {
  const size_t prefix = major == 1 ? 10 : 12;
  if (pad) {
    while ((prefix + header.size() + 1) % 64) header += ' ';
    header += '\n';
  }
  std::vector<std::byte> b(prefix + header.size() + n);
  std::memcpy(b.data(), "\x93NUMPY", 6);
  b[6] = static_cast<std::byte>(major);
  for (size_t i = 0; i < prefix - 8; ++i) b[8 + i] = static_cast<std::byte>((header.size() >> (8 * i)) & 0xFF);
  std::memcpy(b.data() + prefix, header.data(), header.size());
  if (n) std::memcpy(b.data() + prefix + header.size(), data, n);
  return b;
}

Expected<NpyArray> parse(const std::vector<std::byte>& b) { return parse_npy(b.data(), b.size(), "t.npy"); }

std::string temp_path(const char* name) {
  return (std::filesystem::temp_directory_path() / (std::string("synet_npy_test_") + name)).string();
}

TEST(Npy, ReadsNumpyV1Int32) {
  // Header text as numpy 1.24's np.save writes it for np.arange(6, dtype='<i4').reshape(2, 3).
  const int32_t v[6] = {0, 1, 2, 3, 4, 5};
  auto a = parse(npy_bytes(1, "{'descr': '<i4', 'fortran_order': False, 'shape': (2, 3), }", v, sizeof v));
  ASSERT_TRUE(a.ok()) << a.status().to_string();
  EXPECT_EQ(a->dtype, DType::kInt32);
  EXPECT_EQ(a->shape, (Shape{2, 3}));
  ASSERT_EQ(a->data.size(), sizeof v);
  EXPECT_EQ(std::memcmp(a->data.data(), v, sizeof v), 0);
}

TEST(Npy, ReadsV2AndBoolScalarAndKeyOrder) {
  const float f[3] = {1.5f, -2.f, 0.25f};
  auto a = parse(npy_bytes(2, "{'descr': '<f4', 'fortran_order': False, 'shape': (3,), }", f, sizeof f));
  ASSERT_TRUE(a.ok()) << a.status().to_string();
  EXPECT_EQ(a->shape, (Shape{3}));
  EXPECT_EQ(a->dtype, DType::kFloat32);

  const uint8_t t = 1;
  auto s = parse(npy_bytes(1, "{\"shape\": (), \"fortran_order\": False, \"descr\": \"|b1\"}", &t, 1));
  ASSERT_TRUE(s.ok()) << s.status().to_string();
  EXPECT_EQ(s->dtype, DType::kBool);
  EXPECT_EQ(s->shape.rank, 0);
  EXPECT_EQ(s->data.size(), 1u);
}

TEST(Npy, RoundTripsEveryDtype) {
  const std::vector<std::pair<DType, Shape>> cases = {
      {DType::kFloat32, Shape{1, 3, 4, 5}}, {DType::kInt64, Shape{7}}, {DType::kInt32, Shape{2, 0, 3}},
      {DType::kUint8, Shape{}},             {DType::kInt8, Shape{1, 1, 1, 1, 1, 1, 1, 2}},
      {DType::kBool, Shape{3, 2}}};
  const std::string path = temp_path("roundtrip.npy");
  for (const auto& [dt, shape] : cases) {
    std::vector<std::byte> data(static_cast<size_t>(shape.numel()) * dtype_size(dt));
    for (size_t i = 0; i < data.size(); ++i) data[i] = static_cast<std::byte>(dt == DType::kBool ? i % 2 : i * 7);
    ASSERT_TRUE(write_npy(path, dt, shape, data.data()).ok());
    auto a = read_npy(path);
    ASSERT_TRUE(a.ok()) << a.status().to_string();
    EXPECT_EQ(a->dtype, dt);
    EXPECT_EQ(a->shape, shape) << a->shape.to_string();
    EXPECT_EQ(a->data, data);
  }
  std::remove(path.c_str());
}

TEST(Npy, WritesNumpyCompatibleHeader) {
  const int64_t v[2] = {1, 2};
  auto b = encode_npy(DType::kInt64, Shape{2}, v);
  ASSERT_TRUE(b.ok());
  // Magic, version, length and header text padded to a multiple of 64 bytes like numpy's.
  ASSERT_EQ(b->size(), 128u + sizeof v);
  EXPECT_EQ(static_cast<int>((*b)[6]), 1);
  EXPECT_EQ(static_cast<int>((*b)[8]) | static_cast<int>((*b)[9]) << 8, 118);
  const std::string head(reinterpret_cast<const char*>(b->data()) + 10, 118);
  EXPECT_EQ(head.rfind("{'descr': '<i8', 'fortran_order': False, 'shape': (2,), }", 0), 0u) << head;
  EXPECT_EQ(head.back(), '\n');
}

TEST(Npy, ReadsPythonWrittenBundledInput) {
  const auto path = std::filesystem::path(__FILE__).parent_path() / "../../models/bundled/lort_tiny_input.npy";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no " << path;
  auto a = read_npy(path.string());
  ASSERT_TRUE(a.ok()) << a.status().to_string();
  EXPECT_EQ(a->dtype, DType::kFloat32);
  EXPECT_EQ(a->shape, (Shape{1, 3, 240, 320}));
}

void expect_error(const std::vector<std::byte>& b, StatusCode code, const char* needle) {
  auto a = parse(b);
  ASSERT_FALSE(a.ok()) << "accepted: " << needle;
  EXPECT_EQ(a.status().code(), code) << a.status().to_string();
  EXPECT_NE(a.status().message().find(needle), std::string::npos) << a.status().to_string();
  EXPECT_NE(a.status().message().find("t.npy"), std::string::npos) << a.status().to_string();
}

TEST(Npy, RejectsMalformedHeaders) {
  const float f[6] = {};
  const auto bad = StatusCode::kInvalidArgument;
  auto hdr = [&](const char* h, size_t n = sizeof f) { return npy_bytes(1, h, f, n); };
  expect_error(hdr("{'descr': '<f4', 'fortran_order': False}"), bad, "missing key 'shape'");
  expect_error(hdr("{'descr': '<f4', 'descr': '<f4', 'fortran_order': False, 'shape': (6,)}"), bad, "duplicate");
  expect_error(hdr("{'descr': '<f4', 'fortran_order': False, 'shape': (6,), 'x': 1}"), bad, "unknown key");
  expect_error(hdr("{'descr': '<f4', 'fortran_order': false, 'shape': (6,)}"), bad, "True or False");
  expect_error(hdr("{'descr': '<f4', 'fortran_order': False, 'shape': (6)}"), bad, "(n,)");
  expect_error(hdr("{'descr': '<f4', 'fortran_order': False, 'shape': (-6,)}"), bad, "non-negative");
  expect_error(hdr("{'descr': '<f4', 'fortran_order': False, 'shape': (2 3)}"), bad, "','");
  expect_error(hdr("{'descr': '<f4, 'fortran_order': False, 'shape': (6,)}"), bad, "malformed header");
  expect_error(hdr("{'descr': '<f4', 'fortran_order': False, 'shape': (1,1,1,1,1,1,1,1,6)}"), bad, "rank");
  expect_error(hdr("{'descr': '<f4', 'fortran_order': False, 'shape': (99999999999999999999,)}"), bad,
               "too large");
  // Size mismatches and a length field pointing past the end.
  expect_error(hdr("{'descr': '<f4', 'fortran_order': False, 'shape': (7,)}"), bad, "data bytes");
  expect_error(hdr("{'descr': '<f4', 'fortran_order': False, 'shape': (4294967296, 4294967296,)}"), bad,
               "data bytes");
  auto b = hdr("{'descr': '<f4', 'fortran_order': False, 'shape': (6,)}");
  b[8] = std::byte{0xFF};
  b[9] = std::byte{0xFF};
  expect_error(b, bad, "past the end");
  // No terminating newline, and garbage after the dictionary.
  expect_error(npy_bytes(1, "{'descr': '<f4', 'fortran_order': False, 'shape': (6,)}", f, sizeof f, false), bad,
               "newline");
  expect_error(hdr("{'descr': '<f4', 'fortran_order': False, 'shape': (6,)} x"), bad, "newline");
  // Not npy at all, wrong version, truncated.
  std::vector<std::byte> junk(16, std::byte{'a'});
  expect_error(junk, bad, "magic");
  auto v3 = hdr("{'descr': '<f4', 'fortran_order': False, 'shape': (6,)}");
  v3[6] = std::byte{3};
  expect_error(v3, bad, "version 3.0");
  expect_error(std::vector<std::byte>(b.begin(), b.begin() + 8), bad, "truncated");
  // Bool bytes other than 0/1 would break kernels that assume them.
  const uint8_t two = 2;
  expect_error(npy_bytes(1, "{'descr': '|b1', 'fortran_order': False, 'shape': (1,)}", &two, 1), bad, "0 or 1");
}

TEST(Npy, RejectsUnsupportedLayouts) {
  const float f[6] = {};
  const auto u = StatusCode::kUnsupported;
  expect_error(npy_bytes(1, "{'descr': '<f4', 'fortran_order': True, 'shape': (2, 3), }", f, sizeof f), u,
               "fortran_order");
  expect_error(npy_bytes(1, "{'descr': '>f4', 'fortran_order': False, 'shape': (6,), }", f, sizeof f), u,
               "big-endian");
  expect_error(npy_bytes(1, "{'descr': '<f8', 'fortran_order': False, 'shape': (3,), }", f, sizeof f), u,
               "astype(np.float32)");
}

TEST(Npy, ReportsIoErrors) {
  auto a = read_npy("/nonexistent/dir/x.npy");
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.status().code(), StatusCode::kIoError);
  EXPECT_NE(a.status().message().find("/nonexistent/dir/x.npy"), std::string::npos);
  const float f = 0;
  EXPECT_EQ(write_npy("/nonexistent/dir/x.npy", DType::kFloat32, Shape{1}, &f).code(), StatusCode::kIoError);
  EXPECT_EQ(write_npy(temp_path("u.npy"), DType::kUndefined, Shape{1}, &f).code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace synet
