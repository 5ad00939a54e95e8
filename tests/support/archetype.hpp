#pragma once
// The archetype scalar: the smallest type that satisfies the `scalar` concept, nothing more (no
// Eigen traits, no comparison but <, no implicit conversion). It holds a double and rounds like
// one, so a controller in it must compute exactly what a controller in double computes.

#include <qmpc/numerics/scalar_traits.hpp>

#include <cmath>
#include <limits>

namespace qmpc::test {

class archetype {
public:
  archetype() = default;
  explicit archetype(int i) : v_(i) {}
  explicit archetype(double d) : v_(d) {}
  [[nodiscard]] double value() const { return v_; }
  friend archetype operator+(archetype a, archetype b) { return archetype(a.v_ + b.v_); }
  friend archetype operator-(archetype a, archetype b) { return archetype(a.v_ - b.v_); }
  friend archetype operator*(archetype a, archetype b) { return archetype(a.v_ * b.v_); }
  archetype operator-() const { return archetype(-v_); }
  friend bool operator<(archetype a, archetype b) { return a.v_ < b.v_; }

private:
  double v_ = 0;
};

} // namespace qmpc::test

template <>
struct qmpc::scalar_traits<qmpc::test::archetype> {
  using T = qmpc::test::archetype;
  using accumulator = T;
  static constexpr scalar_kind kind = scalar_kind::binary_float;
  static constexpr int precision_bits = 53;
  static const char* name() { return "archetype"; }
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
