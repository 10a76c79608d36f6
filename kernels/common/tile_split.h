// Sharing a GEMM's C tiles between threads when they split N. Whole N panels
// per thread leave the extra panel to one of them: lort's 30x40 maps are 25
// panels of 48 pixels (13 : 12 on two threads) and resnet50's 7x7 layers 11
// panels of 48 output channels (6 : 5). Counting tiles in N-major order
// instead (tile q * m_panels + p) and cutting that sequence evenly gives each
// thread at most one partly owned N panel at either end, split by M panels.
// Each tile is still computed whole by one thread, in the same K blocks, so
// the result does not depend on the split.
#pragma once

#include <cstdint>

namespace synet {

// Calls rect(p0, p1, q0, q1) for the (at most three) rectangles of M panels
// [p0, p1) x N panels [q0, q1) that make up thread t's share of t_count.
template <class Rect>
void for_each_share_rect(int64_t m_panels, int64_t n_panels, int64_t t, int64_t t_count, Rect&& rect) {
  const int64_t tiles = m_panels * n_panels;
  const int64_t begin = tiles * t / t_count, end = tiles * (t + 1) / t_count;
  if (begin >= end) return;
  const int64_t qb = begin / m_panels, pb = begin % m_panels;
  const int64_t qe = end / m_panels, pe = end % m_panels;  // end is exclusive
  if (qb == qe) {
    rect(pb, pe, qb, qb + 1);
    return;
  }
  int64_t q_full = qb;
  if (pb > 0) {
    rect(pb, m_panels, qb, qb + 1);
    ++q_full;
  }
  if (qe > q_full) rect(0, m_panels, q_full, qe);
  if (pe > 0) rect(0, pe, qe, qe + 1);
}

}  // namespace synet
