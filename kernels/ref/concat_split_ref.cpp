#include "ref/concat_split_ref.h"

#include <cstring>

namespace synet::ref {

namespace {
ThreadPool* pool_for(int64_t outer, size_t row_bytes, ThreadPool* pool) {
  return static_cast<double>(outer) * static_cast<double>(row_bytes) >= 256.0 * 1024 ? pool : nullptr;
}
}  // namespace

void concat_ref(const void* const* parts, const size_t* part_bytes, int num_parts, void* out, int64_t outer,
                size_t row_bytes, ThreadPool* pool) {
  auto* dst = static_cast<unsigned char*>(out);
  parallel_for(pool_for(outer, row_bytes, pool), outer, [&](int64_t b, int64_t e) {
    for (int64_t r = b; r < e; ++r) {
      unsigned char* o = dst + static_cast<size_t>(r) * row_bytes;
      for (int k = 0; k < num_parts; ++k) {
        const size_t n = part_bytes[k];
        if (n == 0) continue;
        std::memcpy(o, static_cast<const unsigned char*>(parts[k]) + static_cast<size_t>(r) * n, n);
        o += n;
      }
    }
  });
}

void split_ref(const void* in, int64_t outer, size_t row_bytes, void* const* parts, const size_t* part_bytes,
               int num_parts, ThreadPool* pool) {
  const auto* src = static_cast<const unsigned char*>(in);
  parallel_for(pool_for(outer, row_bytes, pool), outer, [&](int64_t b, int64_t e) {
    for (int64_t r = b; r < e; ++r) {
      const unsigned char* s = src + static_cast<size_t>(r) * row_bytes;
      for (int k = 0; k < num_parts; ++k) {
        const size_t n = part_bytes[k];
        if (n == 0) continue;
        std::memcpy(static_cast<unsigned char*>(parts[k]) + static_cast<size_t>(r) * n, s, n);
        s += n;
      }
    }
  });
}

}  // namespace synet::ref
