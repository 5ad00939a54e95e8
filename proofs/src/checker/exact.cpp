#include <qmpc/proofs/exact.hpp>

#include <gmp.h>

#include <cctype>
#include <stdexcept>

namespace qmpc::proofs {

rational parse_rational(const std::string& text) {
  if (text.empty()) throw std::invalid_argument("an empty number");
  const auto slash = text.find('/');
  const auto all_digits = [](const std::string& s, bool sign) {
    std::size_t i = sign && !s.empty() && (s[0] == '-' || s[0] == '+') ? 1 : 0;
    if (i >= s.size()) return false;
    for (; i < s.size(); ++i)
      if (std::isdigit(static_cast<unsigned char>(s[i])) == 0) return false;
    return true;
  };
  if (slash != std::string::npos) {
    const std::string num = text.substr(0, slash);
    const std::string den = text.substr(slash + 1);
    if (!all_digits(num, true) || !all_digits(den, false))
      throw std::invalid_argument("'" + text + "' is not p/q");
    const integer d(den);
    if (d == 0) throw std::invalid_argument("'" + text + "' has a zero denominator");
    return rational(integer(num[0] == '+' ? num.substr(1) : num), d);
  }
  if (all_digits(text, true)) return rational(integer(text[0] == '+' ? text.substr(1) : text));
  // a decimal: digits, an optional point and an optional exponent, read exactly
  std::size_t i = 0;
  bool negative = false;
  if (text[i] == '-' || text[i] == '+') negative = text[i++] == '-';
  std::string digits;
  int exponent = 0;
  bool point = false;
  for (; i < text.size() && text[i] != 'e' && text[i] != 'E'; ++i) {
    if (text[i] == '.' && !point) {
      point = true;
    } else if (std::isdigit(static_cast<unsigned char>(text[i])) != 0) {
      digits.push_back(text[i]);
      if (point) --exponent;
    } else {
      throw std::invalid_argument("'" + text + "' is not a number");
    }
  }
  if (digits.empty()) throw std::invalid_argument("'" + text + "' is not a number");
  if (i < text.size()) {
    const std::string e = text.substr(i + 1);
    if (!all_digits(e, true) || e.size() > 6)
      throw std::invalid_argument("'" + text + "' has a bad exponent");
    exponent += std::stoi(e);
  }
  rational r{integer(digits)};
  integer ten = 1;
  for (int k = 0; k < (exponent < 0 ? -exponent : exponent); ++k) ten *= 10;
  r = exponent < 0 ? r / rational(ten) : r * rational(ten);
  return negative ? rational(-r) : r;
}

std::string to_string(const rational& x) { return x.str(); }

double to_double(const rational& x) { return x.convert_to<double>(); }

integer floor_of(const rational& x) {
  integer q;
  mpz_fdiv_q(q.backend().data(), mpq_numref(x.backend().data()), mpq_denref(x.backend().data()));
  return q;
}

integer ceil_of(const rational& x) {
  integer q;
  mpz_cdiv_q(q.backend().data(), mpq_numref(x.backend().data()), mpq_denref(x.backend().data()));
  return q;
}

rational pow2(int e) {
  const integer one = 1;
  const integer p = one << (e < 0 ? -e : e);
  return e < 0 ? rational(one, p) : rational(p);
}

rational abs_of(const rational& x) { return x < 0 ? rational(-x) : x; }
const rational& max_of(const rational& a, const rational& b) { return a < b ? b : a; }
const rational& min_of(const rational& a, const rational& b) { return b < a ? b : a; }

rational round_up(const rational& x, int bits) {
  const rational s = pow2(bits);
  return rational(ceil_of(x * s)) / s;
}

rational round_down(const rational& x, int bits) {
  const rational s = pow2(bits);
  return rational(floor_of(x * s)) / s;
}

const char* to_string(rounding r) {
  switch (r) {
  case rounding::floor: return "floor";
  case rounding::nearest: return "nearest";
  case rounding::even: return "even";
  }
  return "?";
}

const char* to_string(overflow o) {
  switch (o) {
  case overflow::saturate: return "saturate";
  case overflow::wrap: return "wrap";
  case overflow::checked: return "checked";
  }
  return "?";
}

int qformat_exact::storage_bits() const {
  return total_bits() <= 16 ? 16 : (total_bits() <= 32 ? 32 : 64);
}

std::string qformat_exact::name() const {
  std::string s = "q" + std::to_string(integer_bits) + "." + std::to_string(fraction_bits);
  if (rnd != rounding::nearest) s += std::string(":") + to_string(rnd);
  if (ovf != overflow::saturate) s += std::string(":") + to_string(ovf);
  return s;
}

rational qformat_exact::lowest() const { return -pow2(integer_bits); }
rational qformat_exact::highest() const { return pow2(integer_bits) - lsb(); }

rational qformat_exact::accumulator_highest() const {
  return (pow2(accumulator_bits() - 1) - 1) * pow2(-2 * fraction_bits);
}
rational qformat_exact::accumulator_lowest() const {
  return -pow2(accumulator_bits() - 1) * pow2(-2 * fraction_bits);
}

rational qformat_exact::round(const rational& x) const {
  const rational scaled = x * pow2(fraction_bits);
  integer r;
  switch (rnd) {
  case rounding::floor: r = floor_of(scaled); break;
  case rounding::nearest: r = floor_of(scaled + rational(1, 2)); break;
  case rounding::even: {
    r = floor_of(scaled);
    const rational rem = scaled - rational(r);
    if (rem > rational(1, 2) || (rem == rational(1, 2) && (r % 2) != 0)) r += 1;
    break;
  }
  }
  return value(r);
}

rational qformat_exact::rounding_error() const {
  return rnd == rounding::floor ? lsb() : rational(lsb() / 2);
}

rational qformat_exact::value(const integer& raw) const {
  return rational(raw) * pow2(-fraction_bits);
}

int qformat_exact::integer_bits_needed(const rational& lo, const rational& hi) const {
  for (int i = 0; i < 4096; ++i)
    if (-pow2(i) <= lo && hi <= pow2(i) - lsb()) return i;
  return 4096;
}

rmatrix multiply(const rmatrix& a, const rmatrix& b) {
  if (a.cols != b.rows) throw std::invalid_argument("multiply: shapes do not match");
  rmatrix c(a.rows, b.cols);
  for (int i = 0; i < a.rows; ++i)
    for (int k = 0; k < a.cols; ++k) {
      const rational& aik = a(i, k);
      if (aik == 0) continue;
      for (int j = 0; j < b.cols; ++j)
        if (b(k, j) != 0) c(i, j) += aik * b(k, j);
    }
  return c;
}

rmatrix transpose(const rmatrix& a) {
  rmatrix t(a.cols, a.rows);
  for (int i = 0; i < a.rows; ++i)
    for (int j = 0; j < a.cols; ++j) t(j, i) = a(i, j);
  return t;
}

rmatrix inverse(const rmatrix& a) {
  if (a.rows != a.cols) throw std::invalid_argument("inverse: not square");
  const int n = a.rows;
  rmatrix w = a;
  rmatrix inv(n, n);
  for (int i = 0; i < n; ++i) inv(i, i) = 1;
  for (int c = 0; c < n; ++c) {
    int pivot = -1;
    for (int r = c; r < n; ++r)
      if (w(r, c) != 0) {
        pivot = r;
        break;
      }
    if (pivot < 0) throw std::domain_error("the matrix is singular");
    if (pivot != c)
      for (int j = 0; j < n; ++j) {
        std::swap(w(c, j), w(pivot, j));
        std::swap(inv(c, j), inv(pivot, j));
      }
    const rational d = w(c, c);
    for (int j = 0; j < n; ++j) {
      w(c, j) /= d;
      inv(c, j) /= d;
    }
    for (int r = 0; r < n; ++r) {
      if (r == c || w(r, c) == 0) continue;
      const rational f = w(r, c);
      for (int j = 0; j < n; ++j) {
        if (w(c, j) != 0) w(r, j) -= f * w(c, j);
        if (inv(c, j) != 0) inv(r, j) -= f * inv(c, j);
      }
    }
  }
  return inv;
}

bool positive_definite(const rmatrix& a) {
  if (a.rows != a.cols) return false;
  rmatrix w = a;
  const int n = a.rows;
  for (int k = 0; k < n; ++k) {
    if (!(w(k, k) > 0)) return false;
    for (int i = k + 1; i < n; ++i) {
      if (w(i, k) == 0) continue;
      const rational f = w(i, k) / w(k, k);
      for (int j = k; j < n; ++j) w(i, j) -= f * w(k, j);
    }
  }
  return true;
}

} // namespace qmpc::proofs
