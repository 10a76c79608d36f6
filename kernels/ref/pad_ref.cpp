#include "ref/pad_ref.h"

#include <cstring>

namespace synet::ref {

namespace {

// Maps an output coordinate to an input one; -1 means "use the constant".
int64_t source_index(int64_t o, int64_t begin, int64_t n, PadMode mode) {
  int64_t i = o - begin;
  if (i >= 0 && i < n) return i;
  switch (mode) {
    case PadMode::kConstant: return -1;
    case PadMode::kEdge: return i < 0 ? 0 : n - 1;
    case PadMode::kReflect: {
      if (n == 1) return 0;
      const int64_t period = 2 * (n - 1);
      i %= period;
      if (i < 0) i += period;
      return i < n ? i : period - i;
    }
  }
  return -1;
}

void fill(unsigned char* dst, int64_t count, const unsigned char* value, size_t es) {
  for (int64_t k = 0; k < count; ++k) std::memcpy(dst + static_cast<size_t>(k) * es, value, es);
}

void pad_rows(const PadParams& p, const unsigned char* in, const unsigned char* value, unsigned char* out,
              int64_t row_begin, int64_t row_end) {
  const int last = p.rank - 1;
  const size_t es = p.elem_size;
  const int64_t on = p.out_dims[static_cast<size_t>(last)];
  const int64_t in_n = p.in_dims[static_cast<size_t>(last)];
  const int64_t b = p.begin[static_cast<size_t>(last)];
  // Output columns [lo, hi) map straight onto input columns [lo - b, hi - b).
  int64_t lo = b < 0 ? 0 : b, hi = b + in_n;
  if (hi > on) hi = on;
  if (lo > hi) lo = hi;
  std::array<int64_t, kMaxRank> in_strides{};
  int64_t acc = 1;
  for (int d = last; d >= 0; --d) {
    in_strides[static_cast<size_t>(d)] = acc;
    acc *= p.in_dims[static_cast<size_t>(d)];
  }
  for (int64_t row = row_begin; row < row_end; ++row) {
    unsigned char* o = out + static_cast<size_t>(row * on) * es;
    int64_t r = row, in_off = 0;
    bool outside = false;
    for (int d = last - 1; d >= 0; --d) {
      const size_t ud = static_cast<size_t>(d);
      const int64_t od = r % p.out_dims[ud];
      r /= p.out_dims[ud];
      const int64_t s = source_index(od, p.begin[ud], p.in_dims[ud], p.mode);
      if (s < 0) outside = true;
      else in_off += s * in_strides[ud];
    }
    if (outside) {
      fill(o, on, value, es);
      continue;
    }
    const unsigned char* irow = in + static_cast<size_t>(in_off) * es;
    if (p.mode == PadMode::kConstant) {
      fill(o, lo, value, es);
      fill(o + static_cast<size_t>(hi) * es, on - hi, value, es);
    } else {
      for (int64_t c = 0; c < lo; ++c)
        std::memcpy(o + static_cast<size_t>(c) * es, irow + static_cast<size_t>(source_index(c, b, in_n, p.mode)) * es, es);
      for (int64_t c = hi; c < on; ++c)
        std::memcpy(o + static_cast<size_t>(c) * es, irow + static_cast<size_t>(source_index(c, b, in_n, p.mode)) * es, es);
    }
    if (hi > lo) std::memcpy(o + static_cast<size_t>(lo) * es, irow + static_cast<size_t>(lo - b) * es, static_cast<size_t>(hi - lo) * es);
  }
}

}  // namespace

void pad_ref(const PadParams& p, const void* in, const void* value, void* out, ThreadPool* pool) {
  int64_t numel = 1;
  for (int d = 0; d < p.rank; ++d) numel *= p.out_dims[static_cast<size_t>(d)];
  if (numel == 0) return;
  const int64_t rows = numel / p.out_dims[static_cast<size_t>(p.rank - 1)];
  const auto* src = static_cast<const unsigned char*>(in);
  const auto* val = static_cast<const unsigned char*>(value);
  auto* dst = static_cast<unsigned char*>(out);
  parallel_for(numel >= 32768 ? pool : nullptr, rows,
               [&](int64_t rb, int64_t re) { pad_rows(p, src, val, dst, rb, re); });
}

}  // namespace synet::ref
