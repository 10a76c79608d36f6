// Direct depthwise 3x3 INT8 convolution (group == in_c == out_c): per channel
// the nine taps are summed exactly into an int32 plane, tap by tap over runs
// of output columns (padding is the zero point, i.e. contributes 0, so
// out-of-image taps are skipped), then the plane is requantised by the kernel
// set's epilogue in one call. Plain C++ (common/qdepthwise_impl.h) compiled
// per kernel set, so the compiler vectorises the tap loops to the set's width;
// the work is memory-bound. Scratch: one int32 output plane per thread.
#pragma once

#include <cstddef>
#include <cstdint>

#include "platform/cpu_features.h"
#include "ref/conv_ref.h"
#include "ref/qgemm_ref.h"

namespace synet {

class ThreadPool;

size_t qdepthwise3x3_scratch_bytes(const ConvParams& p, int num_threads);

// One channel: x / w of that channel, acc a plane of scratch, masks the flat
// path's column masks (nullptr: per-row runs). common/qdepthwise_impl.h.
using QdwChannelFn = void (*)(const ConvParams& p, const uint8_t* xc, int32_t zp, const int8_t* wc, int64_t ch,
                              const QgemmEpilogue& e, QgemmTileEpilogueFn epilogue, int32_t* acc,
                              const int16_t* masks);
// The body compiled for `isa` (the portable build for kScalar).
QdwChannelFn qdepthwise_channel(IsaLevel isa);
#if defined(SYNET_HAVE_X86_KERNELS)
QdwChannelFn qdepthwise_channel_avx2();    // kernels/avx2/qdepthwise_avx2.cpp
QdwChannelFn qdepthwise_channel_avx512();  // kernels/avx512/qdepthwise_avx512.cpp
#endif
#if defined(SYNET_HAVE_NEON_KERNELS)
QdwChannelFn qdepthwise_channel_neon();  // kernels/neon/qdepthwise_neon.cpp
#endif

// w: [C][3][3]; ep as in qconv2d_ref; epilogue: the set's requant epilogue.
// Channels are split across the pool.
void qdepthwise3x3_run(const ConvParams& p, const uint8_t* x, int32_t in_zp, const int8_t* w, const QgemmEpilogue& ep,
                       QdwChannelFn channel, QgemmTileEpilogueFn epilogue, int num_threads, void* scratch,
                       ThreadPool* pool);

}  // namespace synet
