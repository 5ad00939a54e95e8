#pragma once
// Error metrics on vectors of any scalar type, safe on empty vectors (a problem without
// constraints has no multipliers).

#include <Eigen/Core>

#include <algorithm>
#include <cmath>

namespace qmpc {

/// max_i |v_i|, 0 for an empty vector.
template <class Derived>
typename Derived::Scalar max_abs(const Eigen::MatrixBase<Derived>& v) {
  using S = typename Derived::Scalar;
  S m = S(0);
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    const S a = v(i) < S(0) ? S(-v(i)) : S(v(i));
    if (m < a) m = a;
  }
  return m;
}

/// max_i |a_i - b_i|, 0 for empty vectors.
template <class A, class B>
typename A::Scalar max_abs_diff(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b) {
  return max_abs(a - b);
}

/// Bits of agreement of an error at a scale: -log2(error / scale), capped at 53 (double's
/// significand); 53 for a zero error.
inline double bits_of_agreement(double error, double scale) {
  const double rel = scale > 0 ? error / scale : error;
  return rel > 0 ? std::min(53.0, -std::log2(rel)) : 53.0;
}

} // namespace qmpc
