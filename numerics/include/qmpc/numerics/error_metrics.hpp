#pragma once
// Error metrics on vectors of any scalar type, safe on empty vectors (a problem without
// constraints has no multipliers).

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>

namespace qmpc {

/// Whether v is a worse error than worst: larger, or not a number where worst is a number (the
/// first NaN stays the worst). A plain comparison, like std::max, passes over a NaN, so an
/// answer that is not finite would be reported with an error of 0.
template <class S>
bool is_worse(const S& v, const S& worst) {
  if constexpr (std::numeric_limits<S>::has_quiet_NaN) {
    if (!(worst == worst)) return false;
    if (!(v == v)) return true;
  }
  return worst < v;
}

/// The larger of two errors, not a number when either is (is_worse); the NaN returned is the
/// positive quiet one, printed "nan" and not "-nan" whatever sign the arithmetic gave it.
template <class S>
S max_keeping_nan(const S& a, const S& b) {
  const S& m = is_worse(b, a) ? b : a;
  if constexpr (std::numeric_limits<S>::has_quiet_NaN) {
    if (!(m == m)) return std::numeric_limits<S>::quiet_NaN();
  }
  return m;
}

/// max_i |v_i|, 0 for an empty vector, not a number when some v_i is.
template <class Derived>
typename Derived::Scalar max_abs(const Eigen::MatrixBase<Derived>& v) {
  using S = typename Derived::Scalar;
  S m = S(0);
  for (Eigen::Index i = 0; i < v.size(); ++i)
    m = max_keeping_nan(m, v(i) < S(0) ? S(-v(i)) : S(v(i)));
  return m;
}

/// max_i |a_i - b_i|, 0 for empty vectors, not a number when some difference is.
template <class A, class B>
typename A::Scalar max_abs_diff(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b) {
  return max_abs(a - b);
}

/// Bits of agreement of an error at a scale: -log2(error / scale), from 0 (an error as large as
/// the scale, or larger) to 53 (double's significand; a zero error); 0 for an error that is not
/// finite.
inline double bits_of_agreement(double error, double scale) {
  const double rel = scale > 0 ? error / scale : error;
  if (!std::isfinite(rel)) return 0.0;
  return rel > 0 ? std::clamp(-std::log2(rel), 0.0, 53.0) : 53.0;
}

} // namespace qmpc
