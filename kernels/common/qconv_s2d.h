// Space-to-depth form of a stride-2 stem convolution (7x7, pad 3, 3 input
// channels in the LORT and ResNet trunks). With X'[(c, p, q)][Y][X] =
// X[c][2Y + p][2X + q], a k x k stride-2 convolution of X is a k' x k'
// stride-1 convolution of X' (k' = 4 for k = 7) whose output is as large as
// X': every output pixel (y, x) reads X rows 2y - r .. 2y + r, i.e. X' rows
// y + a for a in [floor(-r/2), floor(r/2)] at parity p = (ky - r) mod 2.
// That trades 30 % more multiplies (12 x 16 = 192 against 3 x 49 = 147 per
// pixel) for the stride-1 window packer: the stem was gather-bound at a
// quarter to a third of the VNNI peak. X' is built per run into scratch; the
// zero point fills what lies past the image.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "ref/conv_ref.h"

namespace synet {

class ThreadPool;

// Stride 2 both ways, dilation 1, one group, an odd square kernel >= 5 with
// padding k / 2 at the top and left, at most 4 input channels, and an output
// of ceil(in / 2) each way.
bool qconv_s2d_eligible(const ConvParams& p);

// The stride-1 convolution over X' (one image: batch 1).
ConvParams qconv_s2d_params(const ConvParams& p);

// OIHW int8 weights of p -> those of qconv_s2d_params(p), zero where a tap of
// the k' x k' kernel has no counterpart in the k x k one.
std::vector<int8_t> qconv_s2d_weights(const ConvParams& p, const int8_t* w);

// X' of one image ([4 * in_c][ceil(H/2)][ceil(W/2)]) from x ([in_c][H][W]).
void qconv_s2d_input(const ConvParams& p, const uint8_t* x, uint8_t zero_point, uint8_t* dst, ThreadPool* pool);

size_t qconv_s2d_bytes(const ConvParams& p);

}  // namespace synet
