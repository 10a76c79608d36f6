// The Resize attributes mode, coordinate_transformation_mode and
// nearest_mode, read and checked once for the two ops that resample a map:
// Resize itself and ResizeConv (resize_conv_op.cpp), which samples the resized
// map at the positions a convolution reads.
#pragma once

#include "ops/op_def.h"
#include "ref/resize_ref.h"

namespace synet::compute {

// Rejects cubic mode, tf_crop_and_resize and antialias (Unsupported) and
// unknown strings (InvalidModel).
Status parse_resize_modes(const NodeView& v, ResizeMode* mode, ResizeCoord* coord, ResizeNearest* nearest);

}  // namespace synet::compute
