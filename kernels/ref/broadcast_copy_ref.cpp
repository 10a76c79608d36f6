#include "ref/broadcast_copy_ref.h"

namespace synet::ref {

namespace {

template <class T>
void where_t(const BroadcastPlan& p, const uint8_t* c, const void* x, const void* y, void* out, ThreadPool* pool) {
  const T* px = static_cast<const T*>(x);
  const T* py = static_cast<const T*>(y);
  T* po = static_cast<T*>(out);
  const size_t inner = static_cast<size_t>(p.rank - 1);
  const int64_t sc = p.strides[0][inner], sx = p.strides[1][inner], sy = p.strides[2][inner];
  broadcast_for_each(p, pool, [&](int64_t o, const int64_t* offs, int64_t n) {
    const uint8_t* cc = c + offs[0];
    const T* xx = px + offs[1];
    const T* yy = py + offs[2];
    T* oo = po + o;
    if (sc == 1 && sx == 1 && sy == 1) {
      for (int64_t i = 0; i < n; ++i) oo[i] = cc[i] ? xx[i] : yy[i];
    } else {
      for (int64_t i = 0; i < n; ++i) oo[i] = cc[i * sc] ? xx[i * sx] : yy[i * sy];
    }
  });
}

template <class T>
void expand_t(const BroadcastPlan& p, const void* in, void* out, ThreadPool* pool) {
  const T* pi = static_cast<const T*>(in);
  T* po = static_cast<T*>(out);
  const int64_t s = p.strides[0][static_cast<size_t>(p.rank - 1)];
  broadcast_for_each(p, pool, [&](int64_t o, const int64_t* offs, int64_t n) {
    const T* ii = pi + offs[0];
    T* oo = po + o;
    if (s == 1) {
      for (int64_t i = 0; i < n; ++i) oo[i] = ii[i];
    } else {
      const T val = ii[0];
      for (int64_t i = 0; i < n; ++i) oo[i] = val;
    }
  });
}

}  // namespace

void where_ref(const BroadcastPlan& plan, const uint8_t* cond, const void* x, const void* y, void* out,
               size_t elem_size, ThreadPool* pool) {
  switch (elem_size) {
    case 1: where_t<uint8_t>(plan, cond, x, y, out, pool); break;
    case 2: where_t<uint16_t>(plan, cond, x, y, out, pool); break;
    case 4: where_t<uint32_t>(plan, cond, x, y, out, pool); break;
    case 8: where_t<uint64_t>(plan, cond, x, y, out, pool); break;
    default: break;
  }
}

void expand_ref(const BroadcastPlan& plan, const void* in, void* out, size_t elem_size, ThreadPool* pool) {
  switch (elem_size) {
    case 1: expand_t<uint8_t>(plan, in, out, pool); break;
    case 2: expand_t<uint16_t>(plan, in, out, pool); break;
    case 4: expand_t<uint32_t>(plan, in, out, pool); break;
    case 8: expand_t<uint64_t>(plan, in, out, pool); break;
    default: break;
  }
}

}  // namespace synet::ref
