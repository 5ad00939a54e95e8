#pragma once
// The archetype scalar: the smallest type that satisfies the `scalar` concept, nothing more (no
// Eigen traits, no comparison but <, no implicit conversion). It holds a double and rounds like
// one, so a controller in it must compute exactly what a controller in double computes.
// basic_archetype<Counted> is the same type that also divides and counts its products and
// quotients (the multiply-accumulates qmpc's work estimates bound).

#include <qmpc/numerics/scalar_traits.hpp>

#include <cmath>
#include <cstdint>
#include <limits>

namespace qmpc::test {

template <bool Counted>
class basic_archetype {
public:
  /// products and quotients so far (Counted only)
  inline static std::uint64_t products = 0;
  basic_archetype() = default;
  explicit basic_archetype(int i) : v_(i) {}
  explicit basic_archetype(double d) : v_(d) {}
  [[nodiscard]] double value() const { return v_; }
  friend basic_archetype operator+(basic_archetype a, basic_archetype b) {
    return basic_archetype(a.v_ + b.v_);
  }
  friend basic_archetype operator-(basic_archetype a, basic_archetype b) {
    return basic_archetype(a.v_ - b.v_);
  }
  friend basic_archetype operator*(basic_archetype a, basic_archetype b) {
    if constexpr (Counted) ++products;
    return basic_archetype(a.v_ * b.v_);
  }
  friend basic_archetype operator/(basic_archetype a, basic_archetype b) requires Counted {
    ++products;
    return basic_archetype(a.v_ / b.v_);
  }
  basic_archetype operator-() const { return basic_archetype(-v_); }
  friend bool operator<(basic_archetype a, basic_archetype b) { return a.v_ < b.v_; }

private:
  double v_ = 0;
};

using archetype = basic_archetype<false>;
using counting = basic_archetype<true>;

} // namespace qmpc::test

template <bool Counted>
struct qmpc::scalar_traits<qmpc::test::basic_archetype<Counted>> {
  using T = qmpc::test::basic_archetype<Counted>;
  using accumulator = T;
  static constexpr scalar_kind kind = scalar_kind::binary_float;
  static constexpr int precision_bits = 53;
  static const char* name() { return Counted ? "counting" : "archetype"; }
  static T from_double(double x) { return T(x); }
  static double to_double(T x) { return x.value(); }
  static double resolution() { return std::ldexp(1.0, -52); }
  static double lowest() { return std::numeric_limits<double>::lowest(); }
  static double highest() { return std::numeric_limits<double>::max(); }
  static double default_tolerance() { return 1e-7; }
  static accumulator zero_accumulator() { return T(0); }
  static void mac(accumulator& acc, T a, T b) { acc = acc + a * b; }
  static T round(const accumulator& acc) { return acc; }
  static bool is_finite(T x) { return std::isfinite(x.value()); }
};

// the counting type's epsilon bounds the polish's roundings (relative_epsilon); the archetype
// has none, as it needs none (it does not divide, so the polish never runs in it)
template <>
struct std::numeric_limits<qmpc::test::counting> {
  static constexpr bool is_specialized = true;
  static qmpc::test::counting epsilon() {
    return qmpc::test::counting(std::numeric_limits<double>::epsilon());
  }
};
