#include "ref/gather_ref.h"

#include <cstring>

namespace synet::ref {

namespace {
int64_t index_at(const GatherParams& p, const void* indices, int64_t j) {
  return p.indices_int64 ? static_cast<const int64_t*>(indices)[j]
                         : static_cast<int64_t>(static_cast<const int32_t*>(indices)[j]);
}
}  // namespace

int64_t gather_ref(const GatherParams& p, const void* data, const void* indices, void* out, ThreadPool* pool) {
  // Validate every index before copying, so a bad one never reads out of bounds.
  for (int64_t j = 0; j < p.num_indices; ++j) {
    const int64_t k = index_at(p, indices, j);
    if (k < -p.axis_dim || k >= p.axis_dim) return j;
  }
  const auto* src = static_cast<const unsigned char*>(data);
  auto* dst = static_cast<unsigned char*>(out);
  const size_t slab = static_cast<size_t>(p.axis_dim) * p.inner_bytes;
  const double total = static_cast<double>(p.outer) * static_cast<double>(p.num_indices) * static_cast<double>(p.inner_bytes);
  parallel_for(total >= 256.0 * 1024 ? pool : nullptr, p.outer, [&](int64_t b, int64_t e) {
    for (int64_t o = b; o < e; ++o) {
      for (int64_t j = 0; j < p.num_indices; ++j) {
        int64_t k = index_at(p, indices, j);
        if (k < 0) k += p.axis_dim;
        std::memcpy(dst + (static_cast<size_t>(o * p.num_indices + j)) * p.inner_bytes,
                    src + static_cast<size_t>(o) * slab + static_cast<size_t>(k) * p.inner_bytes, p.inner_bytes);
      }
    }
  });
  return -1;
}

}  // namespace synet::ref
