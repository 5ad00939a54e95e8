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

/// The number format a certificate is written in. A signed Q format qI.F: raw integers from
/// -2^(I+F) to 2^(I+F) - 1, value raw * 2^-F, in the smallest of 16-, 32- and 64-bit storage;
/// sums of products in an accumulator of 64 bits (128 for 64-bit storage) holding raw products
/// at scale 2^-2F. Or a binary floating-point format (f64, f32, f16, bf16): p significand bits
/// (the implicit one included), exponents from emin = 1 - emax to emax, subnormals, every
/// operation rounded to nearest even; its raw integers are the IEEE bit patterns, and its
/// accumulator is the format itself.
struct qformat_exact {
  enum class family { fixed, binary };
  int integer_bits = 15;
  int fraction_bits = 16;
  rounding rnd = rounding::nearest;
  overflow ovf = overflow::saturate;
  family kind = family::fixed;
  int precision = 0; ///< binary: significand bits p
  int emax = 0;      ///< binary: the largest exponent (emin = 1 - emax)

  /// A binary floating-point format: f64 (53, 1023), f32 (24, 127), f16 (11, 15), bf16 (8, 127).
  static qformat_exact binary_format(int precision, int emax);

  [[nodiscard]] bool binary() const { return kind == family::binary; }
  [[nodiscard]] int emin() const { return 1 - emax; }
  /// binary: the exponent field's width
  [[nodiscard]] int exponent_bits() const;
  [[nodiscard]] int total_bits() const {
    return binary() ? 1 + exponent_bits() + precision - 1 : 1 + integer_bits + fraction_bits;
  }
  [[nodiscard]] int storage_bits() const;
  [[nodiscard]] int accumulator_bits() const {
    return binary() ? total_bits() : (storage_bits() == 64 ? 128 : 64);
  }
  [[nodiscard]] std::string name() const;
  /// Q format: 2^-F; binary: the smallest subnormal, 2^(emin + 1 - p)
  [[nodiscard]] rational lsb() const;
  [[nodiscard]] rational lowest() const;
  [[nodiscard]] rational highest() const;
  [[nodiscard]] rational accumulator_lowest() const;
  [[nodiscard]] rational accumulator_highest() const;
  /// x rounded into the format by its rounding mode (monotone), range not applied.
  [[nodiscard]] rational round(const rational& x) const;
  /// A bound on |round(x) - x| over all x: the absolute part (binary: half the smallest
  /// subnormal, 2^(emin - p)).
  [[nodiscard]] rational rounding_error() const;
  /// The relative part: |round(x) - x| <= unit_roundoff() |x| + rounding_error() for every x
  /// (0 for a Q format; 2^-p for binary floating point).
  [[nodiscard]] rational unit_roundoff() const;
  /// The value of a raw integer (binary: an IEEE bit pattern); throws std::invalid_argument for
  /// a pattern that is no finite value of the format.
  [[nodiscard]] rational value(const integer& raw) const;
  /// The raw integer of a value of the format; throws std::invalid_argument when x is none.
  [[nodiscard]] integer raw(const rational& x) const;
  /// The smallest I' >= 0 with [lo, hi] inside the range of qI'.F (fraction bits as here); -1
  /// for binary floating point, which has no integer bits.
  [[nodiscard]] int integer_bits_needed(const rational& lo, const rational& hi) const;
  /// The fraction bits at which the file states accumulator bounds (rounded up).
  [[nodiscard]] int accumulator_file_bits() const { return binary() ? 64 : 2 * fraction_bits; }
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
/// max(0, the largest v' P v over the corners v of the box (v_j = box[j].lo or .hi)), exactly:
/// the corners in Gray-code order, each from the last by one coordinate's change d, v' P v
/// moving by d ((P v)_j + (P' v)_j) + d^2 P_jj. P is square, one row per box entry, at most 30.
rational max_quadratic_at_corners(const rmatrix& P, const std::vector<interval>& box);

} // namespace qmpc::proofs
