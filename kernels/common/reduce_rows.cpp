#include "common/reduce_rows.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "thread_pool.h"

namespace synet {

namespace {

constexpr int64_t kChunk = 256;  // outputs per task: 2 KB of double accumulators on the stack

void reduce_chunk(ReduceKind kind, int64_t red, int64_t inner, const float* x, float* y, int64_t len) {
  double acc[kChunk];
  bool nan[kChunk];
  const double init = kind == ReduceKind::kMax ? -std::numeric_limits<double>::infinity() : 0.0;
  for (int64_t j = 0; j < len; ++j) {
    acc[j] = init;
    nan[j] = false;
  }
  for (int64_t r = 0; r < red; ++r) {
    const float* row = x + r * inner;
    switch (kind) {
      case ReduceKind::kSum:
      case ReduceKind::kMean:
        for (int64_t j = 0; j < len; ++j) acc[j] += static_cast<double>(row[j]);
        break;
      case ReduceKind::kL2:
        for (int64_t j = 0; j < len; ++j) {
          const double v = row[j];
          acc[j] += v * v;
        }
        break;
      case ReduceKind::kMax:
        for (int64_t j = 0; j < len; ++j) {
          const double v = row[j];
          nan[j] = nan[j] || std::isnan(v);
          acc[j] = v > acc[j] ? v : acc[j];
        }
        break;
    }
  }
  for (int64_t j = 0; j < len; ++j) {
    double v = acc[j];
    if (kind == ReduceKind::kMean) v = red > 0 ? v / static_cast<double>(red) : 0.0;
    if (kind == ReduceKind::kL2) v = std::sqrt(v);
    if (nan[j]) v = std::numeric_limits<double>::quiet_NaN();
    y[j] = static_cast<float>(v);
  }
}

}  // namespace

bool reduce_rows_shape(const ReduceParams& p, int64_t* outer, int64_t* red, int64_t* inner) {
  // Size-1 axes are gone from the merged form, so [outer, red] (inner 1),
  // [red] and [] (a reduction of one element) arrive with lower rank.
  *outer = *red = *inner = 1;
  if (p.rank == 0) return true;
  if (p.rank == 1) {  // [red], or [inner] when only size-1 axes are reduced
    (p.reduced[0] ? *red : *inner) = p.dims[0];
    return true;
  }
  if (p.rank == 2 && !p.reduced[0] && p.reduced[1]) {
    *outer = p.dims[0];
    *red = p.dims[1];
    return *red > 0;
  }
  if (p.rank == 2 && p.reduced[0] && !p.reduced[1]) {
    *outer = 1;
    *red = p.dims[0];
    *inner = p.dims[1];
  } else if (p.rank == 3 && !p.reduced[0] && p.reduced[1] && !p.reduced[2]) {
    *outer = p.dims[0];
    *red = p.dims[1];
    *inner = p.dims[2];
  } else {
    return false;
  }
  return *red > 0;
}

void reduce_rows_f32(ReduceKind kind, int64_t outer, int64_t red, int64_t inner, const float* x, float* y,
                     ThreadPool* pool) {
  const int64_t chunks = (inner + kChunk - 1) / kChunk;
  parallel_for(pool, outer * chunks, [&](int64_t begin, int64_t end) {
    for (int64_t t = begin; t < end; ++t) {
      const int64_t o = t / chunks, j0 = (t % chunks) * kChunk;
      const int64_t len = std::min(kChunk, inner - j0);
      reduce_chunk(kind, red, inner, x + o * red * inner + j0, y + o * inner + j0, len);
    }
  });
}

}  // namespace synet
