#include "common/qdepthwise.h"

#include <algorithm>
#include <cstring>

#include "common/qdepthwise_impl.h"
#include "ref/qconv_ref.h"
#include "thread_pool.h"

namespace synet {

namespace {

// Per thread: one int32 plane, rounded up to 16 (the SIMD epilogue reads whole vectors).
int64_t plane_ints(const ConvParams& p) { return (p.out_h * p.out_w + 15) / 16 * 16 + 16; }
// The column masks of the flat path: [3][out_h * out_w] int16, shared by all threads.
int64_t mask_bytes(const ConvParams& p) { return ((3 * p.out_h * p.out_w * 2) + 63) / 64 * 64; }

bool flat_ok(const ConvParams& p) { return p.stride_w == 1 && p.out_w == p.in_w; }

}  // namespace

size_t qdepthwise3x3_scratch_bytes(const ConvParams& p, int num_threads) {
  return static_cast<size_t>(mask_bytes(p)) +
         static_cast<size_t>(std::max(1, num_threads)) * static_cast<size_t>(plane_ints(p)) * sizeof(int32_t);
}

QdwChannelFn qdepthwise_channel(IsaLevel isa) {
  switch (isa) {
#if defined(SYNET_HAVE_X86_KERNELS)
    case IsaLevel::kAvx512: return qdepthwise_channel_avx512();
    case IsaLevel::kAvx2: return qdepthwise_channel_avx2();
#endif
#if defined(SYNET_HAVE_NEON_KERNELS)
    case IsaLevel::kNeon: return qdepthwise_channel_neon();
#endif
    default: return qdw_channel;
  }
}

void qdepthwise3x3_run(const ConvParams& p, const uint8_t* x, int32_t in_zp, const int8_t* w, const QgemmEpilogue& ep,
                       QdwChannelFn channel, QgemmTileEpilogueFn epilogue, int num_threads, void* scratch,
                       ThreadPool* pool) {
  const int pool_threads = pool != nullptr ? pool->num_threads() : 1;
  const int64_t t_count = std::max(1, std::min(num_threads, pool_threads));
  const int64_t total = p.batch * p.out_c;
  auto* masks = static_cast<int16_t*>(scratch);
  auto* base = reinterpret_cast<int32_t*>(static_cast<std::byte*>(scratch) + mask_bytes(p));
  const bool flat = flat_ok(p);
  if (flat) {
    const int64_t plane = p.out_h * p.out_w;
    for (int64_t kw = 0; kw < 3; ++kw) {
      const int64_t off = kw * p.dilation_w - p.pad_left;
      const int64_t lo = std::max<int64_t>(0, -off), hi = std::min(p.out_w, p.in_w - off);
      for (int64_t t = 0; t < plane; ++t) {
        const int64_t ox = t % p.out_w;
        masks[kw * plane + t] = ox >= lo && ox < hi ? 1 : 0;
      }
    }
  }
  parallel_for(pool, t_count, [&](int64_t begin, int64_t end) {
    for (int64_t t = begin; t < end; ++t) {
      int32_t* acc = base + t * plane_ints(p);
      for (int64_t i = total * t / t_count; i < total * (t + 1) / t_count; ++i) {
        const int64_t n = i / p.out_c, ch = i % p.out_c;
        const QgemmEpilogue e = qconv_image_epilogue(p, ep, n);
        channel(p, x + (n * p.in_c + ch) * p.in_h * p.in_w, in_zp, w + ch * 9, ch, e, epilogue, acc,
                flat ? masks : nullptr);
      }
    }
  });
}

}  // namespace synet
