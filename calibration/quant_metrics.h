// How far a quantized tensor is from its FP32 reference, for the calibration
// report. Pearson correlation is reported next to cosine because a score map
// with a positive mean makes cosine look better than the map is.
#pragma once

#include <span>

namespace synet::calib {

// 10·log10(Σ ref² / Σ (ref − test)²); +inf when identical, 0 for an all-zero reference.
double sqnr_db(std::span<const float> ref, std::span<const float> test);
double cosine_similarity(std::span<const float> a, std::span<const float> b);
// 1 for two constant, equal tensors; 0 when either is constant otherwise.
double pearson_correlation(std::span<const float> a, std::span<const float> b);

}  // namespace synet::calib
