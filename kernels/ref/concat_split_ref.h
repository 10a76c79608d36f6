// Byte-generic Concat and Split along one axis. A tensor is viewed as
// [outer, axis * inner] rows; each part owns a contiguous block of every row.
#pragma once

#include <cstddef>
#include <cstdint>

#include "thread_pool.h"

namespace synet::ref {

// parts[k] has part_bytes[k] bytes per row; the joined tensor has row_bytes.
void concat_ref(const void* const* parts, const size_t* part_bytes, int num_parts, void* out, int64_t outer,
                size_t row_bytes, ThreadPool* pool);
void split_ref(const void* in, int64_t outer, size_t row_bytes, void* const* parts, const size_t* part_bytes,
               int num_parts, ThreadPool* pool);

}  // namespace synet::ref
