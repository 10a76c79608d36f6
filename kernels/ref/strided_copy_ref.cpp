#include "ref/strided_copy_ref.h"

#include <cstring>

namespace synet::ref {

StridedCopy make_strided_copy(int rank, const int64_t* dims, const int64_t* strides, int64_t offset,
                              size_t elem_size) {
  StridedCopy p;
  p.offset = offset;
  p.elem_size = elem_size;
  int r = 0;
  bool empty = false;
  for (int d = 0; d < rank; ++d) {
    if (dims[d] == 0) empty = true;
    if (dims[d] == 1) continue;
    if (r > 0 && p.strides[static_cast<size_t>(r - 1)] == strides[d] * dims[d]) {
      p.dims[static_cast<size_t>(r - 1)] *= dims[d];
      p.strides[static_cast<size_t>(r - 1)] = strides[d];
      continue;
    }
    p.dims[static_cast<size_t>(r)] = dims[d];
    p.strides[static_cast<size_t>(r)] = strides[d];
    ++r;
  }
  if (empty) {
    p.rank = 1;
    p.dims[0] = 0;
    return p;
  }
  if (r == 0) {
    p.dims[0] = 1;
    p.strides[0] = 1;
    r = 1;
  }
  p.rank = r;
  return p;
}

namespace {

template <class T>
void copy_rows(const StridedCopy& p, const unsigned char* in, unsigned char* out, int64_t begin, int64_t end) {
  const int inner_dim = p.rank - 1;
  const int64_t n = p.dims[static_cast<size_t>(inner_dim)];
  const int64_t s = p.strides[static_cast<size_t>(inner_dim)];
  std::array<int64_t, kMaxRank> idx{};
  int64_t off = p.offset;
  int64_t r = begin;
  for (int d = inner_dim - 1; d >= 0; --d) {
    const size_t ud = static_cast<size_t>(d);
    idx[ud] = r % p.dims[ud];
    r /= p.dims[ud];
    off += idx[ud] * p.strides[ud];
  }
  const size_t es = sizeof(T);
  for (int64_t row = begin; row < end; ++row) {
    unsigned char* o = out + static_cast<size_t>(row * n) * es;
    if (s == 1) {
      std::memcpy(o, in + off * static_cast<int64_t>(es), static_cast<size_t>(n) * es);
    } else {
      const T* src = reinterpret_cast<const T*>(in) + off;
      T* dst = reinterpret_cast<T*>(o);
      for (int64_t i = 0; i < n; ++i) dst[i] = src[i * s];
    }
    for (int d = inner_dim - 1; d >= 0; --d) {
      const size_t ud = static_cast<size_t>(d);
      off += p.strides[ud];
      if (++idx[ud] < p.dims[ud]) break;
      off -= p.dims[ud] * p.strides[ud];
      idx[ud] = 0;
    }
  }
}

}  // namespace

void strided_copy_ref(const StridedCopy& p, const void* in, void* out, ThreadPool* pool) {
  int64_t numel = 1;
  for (int d = 0; d < p.rank; ++d) numel *= p.dims[static_cast<size_t>(d)];
  if (numel == 0) return;
  const int64_t rows = numel / p.dims[static_cast<size_t>(p.rank - 1)];
  const auto* src = static_cast<const unsigned char*>(in);
  auto* dst = static_cast<unsigned char*>(out);
  ThreadPool* use_pool = numel >= 32768 ? pool : nullptr;
  parallel_for(use_pool, rows, [&](int64_t b, int64_t e) {
    switch (p.elem_size) {
      case 1: copy_rows<uint8_t>(p, src, dst, b, e); break;
      case 2: copy_rows<uint16_t>(p, src, dst, b, e); break;
      case 4: copy_rows<uint32_t>(p, src, dst, b, e); break;
      case 8: copy_rows<uint64_t>(p, src, dst, b, e); break;
      default: break;
    }
  });
}

}  // namespace synet::ref
