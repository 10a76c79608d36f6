// QuantizeLinear / DequantizeLinear: every VecOps table (the portable 1-lane
// build included) against the reference kernels, byte for byte: lengths with
// every vector tail, ties (x/scale = k + 0.5 rounds to even), values past
// both clamps, NaN (-> the zero point), +-Inf, -0, and several scale / zero
// point pairs for uint8 and int8. Output buffers carry guard bytes: a kernel
// must not write past n. One thread and three threads must agree.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <type_traits>
#include <string>
#include <vector>

#include "common/vecops.h"
#include "common/vecops_run.h"
#include "ref/quantize_ref.h"
#include "str_cat.h"
#include "vecops_test_util.h"

namespace synet::test {
namespace {

struct QParams {
  float scale;
  int32_t zp_u8, zp_s8;
};
const QParams kParams[] = {{0.05f, 0, 0}, {0.0173f, 128, -3}, {1.f, 255, 127}, {3.5e-4f, 17, -128}};

std::vector<float> inputs(size_t n, float scale, std::mt19937& rng) {
  std::uniform_real_distribution<float> wide(-300.f * scale, 300.f * scale);
  std::uniform_int_distribution<int> level(-300, 300);
  std::vector<float> x(n);
  for (size_t i = 0; i < n; ++i) {
    switch (i % 4) {
      case 0: x[i] = wide(rng); break;
      case 1: x[i] = (static_cast<float>(level(rng)) + 0.5f) * scale; break;  // a tie, or close to one
      case 2: x[i] = static_cast<float>(level(rng)) * scale; break;
      default: x[i] = wide(rng) * 1e-3f; break;
    }
  }
  const float special[] = {NAN, INFINITY, -INFINITY, -0.f, 0.f, 1e30f, -1e30f, 0.5f * scale, 2.5f * scale};
  for (size_t i = 0; i < n && i < 9; ++i) x[(i * 5) % n] = special[i];
  return x;
}

template <class Q>
void check_quantize(IsaLevel isa, size_t n, const QParams& p, int32_t zp, std::mt19937& rng) {
  const VecOps& k = table(isa);
  const auto x = inputs(n, p.scale, rng);
  constexpr size_t kGuard = 24;
  std::vector<Q> want(n), got1(n + kGuard, Q{0x5A}), got3(n + kGuard, Q{0x5A});
  ThreadPool pool3(3);
  if constexpr (std::is_same_v<Q, uint8_t>) {
    quantize_u8_ref(x.data(), want.data(), static_cast<int64_t>(n), p.scale, zp, nullptr);
    quantize_u8_vec(k, x.data(), got1.data(), static_cast<int64_t>(n), p.scale, zp, nullptr);
    quantize_u8_vec(k, x.data(), got3.data(), static_cast<int64_t>(n), p.scale, zp, &pool3);
  } else {
    quantize_s8_ref(x.data(), want.data(), static_cast<int64_t>(n), p.scale, zp, nullptr);
    quantize_s8_vec(k, x.data(), got1.data(), static_cast<int64_t>(n), p.scale, zp, nullptr);
    quantize_s8_vec(k, x.data(), got3.data(), static_cast<int64_t>(n), p.scale, zp, &pool3);
  }
  const std::string what = cat(std::is_signed_v<Q> ? "s8" : "u8", " n ", n, " scale ", p.scale, " zp ", zp);
  size_t bad = 0;
  for (size_t i = 0; i < n; ++i)
    if ((got1[i] != want[i] || got3[i] != want[i]) && ++bad <= 3)
      ADD_FAILURE() << what << ": [" << i << "] x " << x[i] << " got " << int{got1[i]} << " / " << int{got3[i]}
                    << " want " << int{want[i]};
  EXPECT_EQ(bad, 0u) << what;
  for (size_t i = n; i < n + kGuard; ++i) {
    EXPECT_EQ(got1[i], Q{0x5A}) << what << ": wrote past the end";
    EXPECT_EQ(got3[i], Q{0x5A}) << what << ": wrote past the end";
  }
}

template <class Q>
void check_dequantize(IsaLevel isa, size_t n, const QParams& p, int32_t zp, std::mt19937& rng) {
  const VecOps& k = table(isa);
  std::uniform_int_distribution<int> byte(0, 255);
  std::vector<Q> q(n);
  for (size_t i = 0; i < n; ++i) q[i] = static_cast<Q>(i < 256 ? i : static_cast<size_t>(byte(rng)));  // every level
  constexpr size_t kGuard = 24;
  std::vector<float> want(n), got1(n + kGuard, -7.f), got3(n + kGuard, -7.f);
  ThreadPool pool3(3);
  if constexpr (std::is_same_v<Q, uint8_t>) {
    dequantize_u8_ref(q.data(), want.data(), static_cast<int64_t>(n), p.scale, zp, nullptr);
    dequantize_u8_vec(k, q.data(), got1.data(), static_cast<int64_t>(n), p.scale, zp, nullptr);
    dequantize_u8_vec(k, q.data(), got3.data(), static_cast<int64_t>(n), p.scale, zp, &pool3);
  } else {
    dequantize_s8_ref(q.data(), want.data(), static_cast<int64_t>(n), p.scale, zp, nullptr);
    dequantize_s8_vec(k, q.data(), got1.data(), static_cast<int64_t>(n), p.scale, zp, nullptr);
    dequantize_s8_vec(k, q.data(), got3.data(), static_cast<int64_t>(n), p.scale, zp, &pool3);
  }
  const std::string what = cat("dequantize ", std::is_signed_v<Q> ? "s8" : "u8", " n ", n, " zp ", zp);
  std::vector<float> g1(got1.begin(), got1.begin() + static_cast<std::ptrdiff_t>(n));
  std::vector<float> g3(got3.begin(), got3.begin() + static_cast<std::ptrdiff_t>(n));
  expect_equal(g1, want, what);
  expect_equal(g3, want, what + " (3 threads)");
  for (size_t i = n; i < n + kGuard; ++i) EXPECT_EQ(got1[i], -7.f) << what << ": wrote past the end";
}

class QuantizeVec : public ::testing::TestWithParam<IsaLevel> {};

const size_t kLengths[] = {1, 2, 7, 8, 9, 15, 16, 17, 31, 33, 63, 64, 65, 255, 256, 1000, 100003};

TEST_P(QuantizeVec, QuantizeEqualsReference) {
  std::mt19937 rng(2026);
  for (const QParams& p : kParams)
    for (size_t n : kLengths) {
      check_quantize<uint8_t>(GetParam(), n, p, p.zp_u8, rng);
      check_quantize<int8_t>(GetParam(), n, p, p.zp_s8, rng);
    }
}

TEST_P(QuantizeVec, DequantizeEqualsReference) {
  std::mt19937 rng(7);
  for (const QParams& p : kParams)
    for (size_t n : kLengths) {
      check_dequantize<uint8_t>(GetParam(), n, p, p.zp_u8, rng);
      check_dequantize<int8_t>(GetParam(), n, p, p.zp_s8, rng);
    }
}

INSTANTIATE_TEST_SUITE_P(Isa, QuantizeVec, ::testing::ValuesIn(table_params()), isa_param_name);

}  // namespace
}  // namespace synet::test
