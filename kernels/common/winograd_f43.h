// Winograd F(4x4, 3x3) for 3x3 stride-1 convolution, any dilation, NCHW.
//
// Dilation d: output pixels whose coordinates share a residue mod d form an
// ordinary 3x3 convolution over the input sub-sampled by d (the "phase"
// grids), so every phase is tiled into 4x4 output tiles reading 6x6 input
// patches with step d. Tiles of all phases go into one list, so the 36
// per-frequency GEMMs see every tile of the layer as their N dimension.
//
// Per block of tiles the kernel runs
//   V[xi][c][t] = (B^T d B)[xi]   input transform       (this file's tables)
//   M[xi]       = U[xi] · V[xi]   36 GEMMs, K = in_c     (kernels/common/sgemm)
//   y           = A^T M A         output transform + bias, residual, activation
// with U[xi][oc][c] = (G g G^T)[xi] made once at load. It needs 4x fewer
// multiplies than direct convolution; the transforms cost O(C·tiles) and are
// vectorised across tiles.
//
// Points 0, ±1, ±2, ∞ (Lavin & Gray 2015). Rounding: outputs differ from a
// direct convolution by a few 1e-6 relative to the output range.
#pragma once

#include <cstdint>

#include "platform/cpu_features.h"
#include "ref/conv_ref.h"

namespace synet {

constexpr int kWinoAlpha = 6;    // input patch 6x6
constexpr int kWinoTile = 4;     // output tile 4x4
constexpr int kWinoPoints = 36;  // alpha^2 frequency components

// One 4x4 output tile: its 6x6 input patch starts at (iy, ix) and steps by
// the dilation; its output pixels start at (oy, ox), same step.
struct WinoTile {
  int32_t iy, ix, oy, ox;
};

struct WinoGeometry {
  int64_t in_h, in_w, out_h, out_w;
  int64_t dil_h, dil_w;
};

// Where each tile's alpha x alpha patch lies in an input plane, for one
// gather per patch point and kLanes tiles instead of copying patches value
// by value (the patches overlap and sit at a stride): for tile t < ld and
// point p = i * alpha + j,
//   idx[(t / 16) * alpha^2 * 16 + p * 16 + t % 16]  offset of the value in the plane,
//   keep[same]                                       1, or 0 where it is padding or t >= n
// (idx 0 there, so every gather stays inside the plane). ld is a multiple
// of 16, and every kernel set's vector width divides 16. 288 bytes per
// F(4x4) tile: under a third of one input channel's 16 pixels x 16+ channels.
void winograd_gather_table(const WinoGeometry& g, const WinoTile* tiles, int64_t n, int64_t ld, int alpha,
                           int32_t* idx, float* keep);

// Input transform of tiles [t_first, t_first + n_pad) of the gather table
// above (t_first a multiple of nr, n_pad of nr), channels [c0, c1), one image
// x [channels][plane]. Writes V as packed SGEMM B panels of width nr:
//   v[xi * xi_stride + (t / nr) * channels * nr + c * nr + t % nr], t from 0,
// lanes the table marks as padding or past the last tile as zero. Vectors of
// tiles that start at or past n_live (the block's real tiles) are stored as
// zeros without being gathered: a block's last panel may hold a few tiles
// (resnet50's 56x56 layers: 196 tiles, the fifth panel of 48 holds 4).
// `tiles` is the list the table was made from (tile t at tiles[t]), `g` its
// geometry: where the tiles of a vector are neighbours along a row of tiles,
// AVX-512 loads their patch rows as contiguous stretches instead of
// gathering them.
using WinoInputFn = void (*)(const WinoGeometry& g, const WinoTile* tiles, const int32_t* idx, const float* keep,
                             int64_t t_first, int64_t n_live, int64_t n_pad, const float* x, int64_t plane, int64_t c0,
                             int64_t c1, int64_t channels, int nr, float* v, int64_t xi_stride);

// Output epilogue: bias [out_c] or null, residual (like y) or null, then act.
struct WinoEpilogue {
  const float* bias = nullptr;
  const float* residual = nullptr;
  ConvActivation act = ConvActivation::kNone;
  float clip_min = 0.f, clip_max = 0.f;
};

// Output transform of `n` tiles for output channels [oc0, oc1):
// M element (xi, oc, t) at m[xi * xi_stride + oc * ldm + t]; y is one image
// [out_c][out_h][out_w] (residual likewise).
using WinoOutputFn = void (*)(const WinoGeometry& g, const WinoTile* tiles, int64_t n, const float* m, int64_t ldm,
                              int64_t xi_stride, int64_t oc0, int64_t oc1, const WinoEpilogue& ep, float* y);

struct WinoTransforms {
  WinoInputFn input = nullptr;
  WinoOutputFn output = nullptr;
  const char* name = "";
};

// The transforms compiled for `isa` (the portable ones when that set is not
// in this binary).
const WinoTransforms& winograd_f43_transforms(IsaLevel isa);
const WinoTransforms& winograd_f43_transforms_portable();
#if defined(SYNET_HAVE_X86_KERNELS)
const WinoTransforms& winograd_f43_transforms_avx2();
const WinoTransforms& winograd_f43_transforms_avx512();
#endif
#if defined(SYNET_HAVE_NEON_KERNELS)
const WinoTransforms& winograd_f43_transforms_neon();
#endif

// U = G g G^T for one 3x3 filter g (row-major), computed in double: u[36].
void winograd_f43_filter(const float* g, float* u);

// Output tiles of tile x tile pixels of a 3x3 stride-1 convolution with this
// geometry and padding, over every dilation phase, in order; writes up to
// `cap` and returns the count needed. (F(2x2): winograd_f23.h.)
int64_t winograd_tiles(const ConvParams& p, int tile, WinoTile* out, int64_t cap);
inline int64_t winograd_f43_tiles(const ConvParams& p, WinoTile* out, int64_t cap) {
  return winograd_tiles(p, kWinoTile, out, cap);
}

}  // namespace synet
