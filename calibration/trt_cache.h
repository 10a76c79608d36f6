// Our calibrated ranges as a TensorRT INT8 calibration cache, so a team that
// deploys on a Jetson with TensorRT can reuse this calibration
// (IInt8Calibrator::readCalibrationCache). The text format: a header line
// naming the calibrator, then one `tensor_name: HEX` line per tensor, HEX
// being the 8 hex digits of the big-endian IEEE-754 float32 scale. TensorRT
// is symmetric int8, so the scale is max(|lo|, |hi|) / 127.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "range_estimator.h"

namespace synet::calib {

std::string trt_calibration_cache(const std::vector<std::pair<std::string, Range>>& ranges,
                                  const std::string& header = "TRT-8601-EntropyCalibration2");

}  // namespace synet::calib
