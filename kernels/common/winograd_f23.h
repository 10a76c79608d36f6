// Winograd F(2x2, 3x3) for 3x3 stride-1 convolution on small maps, any
// dilation, NCHW, in the pixel-major form (conv_winograd_pixel_major_kernel.cpp):
// the 16 per-frequency GEMMs are M[xi]^T = V[xi]^T · U[xi]^T, tiles as rows
// and output channels as columns.
//
// Why F(2x2) there and F(4x4) elsewhere (winograd_f43.h): on a small map the
// transformed weights U are streamed from memory once per run and each is
// used by only as many GEMM rows as there are tiles. ResNet's 14x14 stage is
// 16 tiles of 4x4 but 49 of 2x2: F(4x4) needs 36/16 multiplies per output
// but 4x the direct weights' bytes, F(2x2) 16/4 multiplies and 16/9 of the
// bytes, and at 14x14 with 256 channels the bytes decide.
//
// Dilation d: as in F(4x4), the output pixels of each phase (py, px) in
// [0, d)^2 form an ordinary convolution over the input sub-sampled by d;
// tiles of every phase go into one list.
//
// Points 0, ±1, ∞ (Lavin & Gray 2015): exact in float for the transforms'
// coefficients (0, ±1, ±1/2), so rounding is closer to direct summation
// than F(4x4)'s.
#pragma once

#include <cstdint>

#include "common/winograd_f43.h"  // WinoTile, WinoGeometry
#include "platform/cpu_features.h"
#include "ref/conv_ref.h"

namespace synet {

constexpr int kWino23Alpha = 4;    // input patch 4x4
constexpr int kWino23Tile = 2;     // output tile 2x2
constexpr int kWino23Points = 16;  // alpha^2 frequency components

// Input transform of channels [c0, c1) of one image x [channels][plane],
// with winograd_gather_table (alpha 4): a plain matrix per frequency,
//   v[xi * xi_stride + c * ld + t], lanes t >= n zero.
using Wino23InputFn = void (*)(const int32_t* idx, const float* keep, int64_t ld, const float* x, int64_t plane,
                               int64_t c0, int64_t c1, float* v, int64_t xi_stride);

// Output transform with the output channels along the vector lanes: M
// element (xi, t, oc) at m[xi * xi_stride + t * ldm + oc]. Writes each
// tile's pixels plus bias (null: none) as yt[(oy * out_w + ox) * ld_yt + oc]
// for output channels [oc0, oc1); the caller transposes yt into NCHW.
using Wino23OutputFn = void (*)(const WinoGeometry& g, const WinoTile* tiles, int64_t n, const float* m,
                                int64_t ldm, int64_t xi_stride, int64_t oc0, int64_t oc1, const float* bias,
                                float* yt, int64_t ld_yt);

struct Wino23Transforms {
  Wino23InputFn input = nullptr;
  Wino23OutputFn output = nullptr;
  const char* name = "";
};

const Wino23Transforms& winograd_f23_transforms(IsaLevel isa);
const Wino23Transforms& winograd_f23_transforms_portable();
#if defined(SYNET_HAVE_X86_KERNELS)
const Wino23Transforms& winograd_f23_transforms_avx2();
const Wino23Transforms& winograd_f23_transforms_avx512();
#endif
#if defined(SYNET_HAVE_NEON_KERNELS)
const Wino23Transforms& winograd_f23_transforms_neon();
#endif

// U = G g G^T for one 3x3 filter g (row-major), computed in double: u[16].
void winograd_f23_filter(const float* g, float* u);

// 2x2 tiles of a 3x3 stride-1 convolution with this geometry and padding
// (all phases, in order); writes up to `cap` and returns the count needed.
inline int64_t winograd_f23_tiles(const ConvParams& p, WinoTile* out, int64_t cap) {
  return winograd_tiles(p, kWino23Tile, out, cap);
}

}  // namespace synet
