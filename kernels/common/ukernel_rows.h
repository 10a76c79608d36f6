// Row-count dispatch for the SGEMM micro-kernels (kernels/<isa>/sgemm_*.cpp):
// an edge tile of m < MR rows runs a k loop compiled for exactly m rows, so
// the padded rows' FMAs (never stored) are not done. On 7x7 maps (49 pixels:
// 6 panels of 8 and one of 1) they were 1/8 of the work.
#pragma once

#include <type_traits>
#include <utility>

namespace synet {

// Calls f(std::integral_constant<int, R>{}) with R = m for 1 <= m < MR, and
// R = MR otherwise.
template <int MR, class F, int... Rs>
inline void with_live_rows_impl(int m, F&& f, std::integer_sequence<int, Rs...>) {
  if (m >= MR || m < 1) {
    f(std::integral_constant<int, MR>{});
    return;
  }
  (void)((m == Rs + 1 ? (f(std::integral_constant<int, Rs + 1>{}), true) : false) || ...);
}

template <int MR, class F>
inline void with_live_rows(int m, F&& f) {
  with_live_rows_impl<MR>(m, std::forward<F>(f), std::make_integer_sequence<int, MR - 1>{});
}

}  // namespace synet
