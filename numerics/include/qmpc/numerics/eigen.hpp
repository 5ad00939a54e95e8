#pragma once
// Eigen integration of qmpc::fixed: NumTraits with the format's own epsilon, precision, range
// and operation costs (nothing inherited from double). The math functions Eigen calls (abs,
// sqrt, min, max, isfinite, ...) are found by argument-dependent lookup in namespace qmpc.

#include <qmpc/numerics/fixed.hpp>

#include <Eigen/Core>

namespace Eigen {

template <int I, int F, class R, class O>
struct NumTraits<qmpc::fixed<I, F, R, O>> : GenericNumTraits<qmpc::fixed<I, F, R, O>> {
  using T = qmpc::fixed<I, F, R, O>;
  using Real = T;
  using NonInteger = T;
  using Literal = T;
  using Nested = T;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 0,
    ReadCost = 1,
    // Add: integer add plus a range check. Mul: widening multiply, rounding shift, range check;
    // 64-bit storage needs a 128-bit product.
    AddCost = 2,
    MulCost = (1 + I + F) > 32 ? 10 : 4
  };
  /// One LSB: the spacing of the format everywhere (absolute, not relative).
  static constexpr T epsilon() noexcept { return T::lsb(); }
  /// 64 LSB (capped at the largest value for tiny formats): a dot product of a few dozen terms,
  /// each rounded once, is accurate to about that many LSB.
  static constexpr T dummy_precision() noexcept {
    return T::from_raw(static_cast<typename T::rep>(T::max_raw < 64 ? T::max_raw : 64));
  }
  static constexpr T highest() noexcept { return T::highest(); }
  static constexpr T lowest() noexcept { return T::lowest(); }
  static constexpr int digits10() noexcept { return std::numeric_limits<T>::digits10; }
  static constexpr int digits() noexcept { return I + F; }
  static constexpr T infinity() noexcept { return T::highest(); }
  static constexpr T quiet_NaN() noexcept { return T{}; }
};

} // namespace Eigen
