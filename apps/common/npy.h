// NumPy .npy files (format versions 1.0 and 2.0) for the CLI and the tests.
//
// Only what the runtime can hold is accepted: little-endian float32, int64,
// int32, uint8, int8 and bool ('<f4', '<i8', '<i4', '|u1', '|i1', '|b1'), in C
// order, rank <= kMaxRank. Anything else is an error that says what was found
// and how to convert it (e.g. arr.astype(np.float32)), never a guess.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "synet/status.h"
#include "synet/tensor_types.h"

namespace synet {

struct NpyArray {
  DType dtype = DType::kUndefined;
  Shape shape;
  std::vector<std::byte> data;  // numel * dtype_size bytes, C order
};

Expected<NpyArray> read_npy(const std::string& path);
// The contents of a whole .npy file already in memory; `what` names it in errors.
Expected<NpyArray> parse_npy(const void* bytes, size_t nbytes, const std::string& what);

// Writes version 1.0 (2.0 when the header needs it); `data` holds numel * dtype_size bytes.
Status write_npy(const std::string& path, DType dtype, const Shape& shape, const void* data);
// The complete file image write_npy() would write.
Expected<std::vector<std::byte>> encode_npy(DType dtype, const Shape& shape, const void* data);

}  // namespace synet
