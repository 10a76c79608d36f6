// uint8 MaxPool: the separable kernel equals maxpool2d_u8_ref byte for byte,
// and the reference equals the float MaxPool on the same levels (the
// definition: max over the taps inside the input), over random windows,
// strides, dilations, asymmetric pads, 1 vs 3 threads.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "common/qmaxpool.h"
#include "ref/pool_ref.h"
#include "thread_pool.h"

namespace synet {
namespace {

TEST(QMaxPool, SeparableEqualsReferenceAndFloatPool) {
  std::mt19937 rng(31);
  std::uniform_int_distribution<int> u(0, 1 << 20);
  ThreadPool pool3(3);
  for (int iter = 0; iter < 300; ++iter) {
    PoolParams p;
    p.planes = 1 + u(rng) % 5;
    p.kernel_h = 1 + u(rng) % 4;
    p.kernel_w = 1 + u(rng) % 4;
    p.stride_h = 1 + u(rng) % 3;
    p.stride_w = 1 + u(rng) % 3;
    p.dilation_h = 1 + u(rng) % 2;
    p.dilation_w = 1 + u(rng) % 2;
    p.pad_top = u(rng) % p.kernel_h;
    p.pad_left = u(rng) % p.kernel_w;
    p.pad_bottom = u(rng) % p.kernel_h;
    p.pad_right = u(rng) % p.kernel_w;
    p.in_h = 1 + u(rng) % 17;
    p.in_w = 1 + u(rng) % 70;
    const int64_t eh = p.dilation_h * (p.kernel_h - 1) + 1, ew = p.dilation_w * (p.kernel_w - 1) + 1;
    if (p.in_h + p.pad_top + p.pad_bottom < eh || p.in_w + p.pad_left + p.pad_right < ew) continue;
    p.out_h = (p.in_h + p.pad_top + p.pad_bottom - eh) / p.stride_h + 1;
    p.out_w = (p.in_w + p.pad_left + p.pad_right - ew) / p.stride_w + 1;
    std::vector<uint8_t> x(static_cast<size_t>(p.planes * p.in_h * p.in_w));
    for (auto& v : x) v = static_cast<uint8_t>(u(rng));
    const size_t n_out = static_cast<size_t>(p.planes * p.out_h * p.out_w);
    std::vector<uint8_t> want(n_out), got(n_out, 7), got3(n_out, 9);
    maxpool2d_u8_ref(p, x.data(), want.data(), nullptr);
    std::vector<std::byte> scratch(qmaxpool2d_scratch_bytes(p, 3));
    qmaxpool2d_u8(p, x.data(), got.data(), scratch.data(), 1, nullptr);
    qmaxpool2d_u8(p, x.data(), got3.data(), scratch.data(), 3, &pool3);
    ASSERT_EQ(want, got) << "iter " << iter;
    ASSERT_EQ(want, got3) << "iter " << iter;
    std::vector<float> xf(x.begin(), x.end()), yf(n_out);
    maxpool2d_f32_ref(p, xf.data(), yf.data(), nullptr);
    for (size_t i = 0; i < n_out; ++i)
      if (yf[i] > -1.f) {  // -inf: a window with no tap inside (the u8 form gives 0)
        ASSERT_EQ(static_cast<float>(want[i]), yf[i]) << "iter " << iter << " output " << i;
      }
  }
}

}  // namespace
}  // namespace synet
