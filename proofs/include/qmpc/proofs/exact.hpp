#pragma once
// Exact arithmetic for certificates: rationals (GMP through Boost.Multiprecision) and the
// arithmetic of a Q format as exact integer operations followed by one known rounding. The
// checker builds on this header alone; it knows nothing of the controller's code.

#include <boost/multiprecision/gmp.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace qmpc::proofs {

using rational = boost::multiprecision::number<boost::multiprecision::gmp_rational,
                                               boost::multiprecision::et_off>;
using integer =
    boost::multiprecision::number<boost::multiprecision::gmp_int, boost::multiprecision::et_off>;

/// A rational from "p/q", "p" or a decimal ("-1.25", "3e-2"); throws std::invalid_argument.
rational parse_rational(const std::string& text);
/// "p/q" (or "p"), exact.
std::string to_string(const rational& x);
/// The nearest double (for messages and tables; never for a decision).
double to_double(const rational& x);
/// floor(x) and ceil(x) as integers.
integer floor_of(const rational& x);
integer ceil_of(const rational& x);
/// 2^e for any integer e.
rational pow2(int e);
rational abs_of(const rational& x);
const rational& max_of(const rational& a, const rational& b);
const rational& min_of(const rational& a, const rational& b);
/// A dyadic upper (lower) bound of x with `bits` fraction bits: keeps files short where the
/// exact value has a long denominator, and stays sound for the side it bounds.
rational round_up(const rational& x, int bits);
rational round_down(const rational& x, int bits);

enum class rounding { floor, nearest, even };
enum class overflow { saturate, wrap, checked };
const char* to_string(rounding r);
const char* to_string(overflow o);

/// A signed Q format qI.F: raw integers from -2^(I+F) to 2^(I+F) - 1, value raw * 2^-F, in the
/// smallest of 16-, 32- and 64-bit storage; sums of products in an accumulator of 64 bits (128
/// for 64-bit storage) holding raw products at scale 2^-2F.
struct qformat_exact {
  int integer_bits = 15;
  int fraction_bits = 16;
  rounding rnd = rounding::nearest;
  overflow ovf = overflow::saturate;

  [[nodiscard]] int total_bits() const { return 1 + integer_bits + fraction_bits; }
  [[nodiscard]] int storage_bits() const;
  [[nodiscard]] int accumulator_bits() const { return storage_bits() == 64 ? 128 : 64; }
  [[nodiscard]] std::string name() const;
  [[nodiscard]] rational lsb() const { return pow2(-fraction_bits); }
  [[nodiscard]] rational lowest() const;
  [[nodiscard]] rational highest() const;
  [[nodiscard]] rational accumulator_lowest() const;
  [[nodiscard]] rational accumulator_highest() const;
  /// x rounded into the format's grid by its rounding mode (monotone), range not applied.
  [[nodiscard]] rational round(const rational& x) const;
  /// A bound on |round(x) - x| over all x.
  [[nodiscard]] rational rounding_error() const;
  /// raw * 2^-F
  [[nodiscard]] rational value(const integer& raw) const;
  /// The smallest I' >= 0 with [lo, hi] inside the range of qI'.F (fraction bits as here).
  [[nodiscard]] int integer_bits_needed(const rational& lo, const rational& hi) const;
  [[nodiscard]] bool holds(const rational& lo, const rational& hi) const {
    return lowest() <= lo && hi <= highest();
  }
  [[nodiscard]] bool accumulator_holds(const rational& max_abs) const {
    return max_abs <= accumulator_highest();
  }
};

/// A closed interval of rationals.
struct interval {
  rational lo, hi;
  [[nodiscard]] rational max_abs() const { return max_of(abs_of(lo), abs_of(hi)); }
};

/// Row-major rational matrix.
struct rmatrix {
  int rows = 0;
  int cols = 0;
  std::vector<rational> v;
  rmatrix() = default;
  rmatrix(int r, int c) : rows(r), cols(c), v(static_cast<std::size_t>(r * c)) {}
  rational& operator()(int i, int j) { return v[static_cast<std::size_t>(i * cols + j)]; }
  const rational& operator()(int i, int j) const {
    return v[static_cast<std::size_t>(i * cols + j)];
  }
};

rmatrix multiply(const rmatrix& a, const rmatrix& b);
rmatrix transpose(const rmatrix& a);
/// The exact inverse (Gauss-Jordan); throws std::domain_error when singular.
rmatrix inverse(const rmatrix& a);
/// Whether a symmetric matrix is positive definite (exact LDL': every pivot > 0).
bool positive_definite(const rmatrix& a);

} // namespace qmpc::proofs
