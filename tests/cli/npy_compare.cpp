// npy_compare GOT.npy WANT.npy [min_cosine] [max_abs_over_range]
// Prints cosine similarity and max abs error / range of WANT; exits 1 when
// either bound is violated or shapes differ. Used by the CLI tests.
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "npy.h"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: npy_compare GOT.npy WANT.npy [min_cosine] [max_abs_over_range]\n");
    return 2;
  }
  const double min_cos = argc > 3 ? std::atof(argv[3]) : 0.99999;
  const double max_rel = argc > 4 ? std::atof(argv[4]) : 1e-4;
  auto got = synet::read_npy(argv[1]);
  auto want = synet::read_npy(argv[2]);
  if (!got.ok() || !want.ok()) {
    std::fprintf(stderr, "%s\n", (!got.ok() ? got.status() : want.status()).to_string().c_str());
    return 1;
  }
  if (got->shape != want->shape || got->dtype != synet::DType::kFloat32 || want->dtype != synet::DType::kFloat32) {
    std::fprintf(stderr, "shape/dtype mismatch: %s %s vs %s %s\n", synet::dtype_name(got->dtype),
                 got->shape.to_string().c_str(), synet::dtype_name(want->dtype), want->shape.to_string().c_str());
    return 1;
  }
  const auto* a = reinterpret_cast<const float*>(got->data.data());
  const auto* b = reinterpret_cast<const float*>(want->data.data());
  const int64_t n = got->shape.numel();
  double dot = 0, na = 0, nb = 0, max_abs = 0, lo = INFINITY, hi = -INFINITY;
  for (int64_t i = 0; i < n; ++i) {
    dot += static_cast<double>(a[i]) * b[i];
    na += static_cast<double>(a[i]) * a[i];
    nb += static_cast<double>(b[i]) * b[i];
    max_abs = std::fmax(max_abs, std::fabs(static_cast<double>(a[i]) - b[i]));
    lo = std::fmin(lo, b[i]);
    hi = std::fmax(hi, b[i]);
  }
  const double cosine = (na > 0 && nb > 0) ? dot / std::sqrt(na * nb) : (na == nb ? 1.0 : 0.0);
  const double range = hi > lo ? hi - lo : 1.0;
  std::printf("cosine %.8f  max_abs %.3e  range %.4g  max_abs/range %.3e\n", cosine, max_abs, range, max_abs / range);
  const bool ok = std::isfinite(cosine) && cosine >= min_cos && max_abs / range <= max_rel;
  return ok ? 0 : 1;
}
