#pragma once
// Host side: Eigen integration. NumTraits of qmpc::fixed with the format's own epsilon,
// precision, range and operation costs (nothing inherited from double), and the traits of
// Eigen's own narrow floats, Eigen::half (f16) and Eigen::bfloat16 (bf16). The math functions
// Eigen calls on fixed (abs, sqrt, min, max, isfinite, ...) are found by argument-dependent
// lookup in namespace qmpc.

#include <qmpc/numerics/scalar_traits.hpp>

#include <Eigen/Core>

namespace qmpc {

template <>
struct scalar_traits<Eigen::half> : detail::float_traits_base<Eigen::half, 11> {
  static constexpr const char* name() { return "f16"; }
};

template <>
struct scalar_traits<Eigen::bfloat16> : detail::float_traits_base<Eigen::bfloat16, 8> {
  static constexpr const char* name() { return "bf16"; }
};

} // namespace qmpc

namespace Eigen {

template <int I, int F, class R, class O, class E>
struct NumTraits<qmpc::fixed<I, F, R, O, E>> : GenericNumTraits<qmpc::fixed<I, F, R, O, E>> {
  using T = qmpc::fixed<I, F, R, O, E>;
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
