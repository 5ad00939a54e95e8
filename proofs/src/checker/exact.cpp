#include <qmpc/proofs/exact.hpp>

#include <gmp.h>

#include <algorithm>
#include <bit>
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

namespace {

// floor(log2 a) for a > 0
int floor_log2(const rational& a) {
  const long n = static_cast<long>(mpz_sizeinbase(mpq_numref(a.backend().data()), 2));
  const long d = static_cast<long>(mpz_sizeinbase(mpq_denref(a.backend().data()), 2));
  int e = static_cast<int>(n - d); // 2^(e - 1) < a < 2^(e + 1)
  if (a < pow2(e)) --e;
  return e;
}

// the nearest integer to x, ties to even
integer nearest_even(const rational& x) {
  integer r = floor_of(x);
  const rational rem = x - rational(r);
  if (rem > rational(1, 2) || (rem == rational(1, 2) && (r % 2) != 0)) r += 1;
  return r;
}

} // namespace

qformat_exact qformat_exact::binary_format(int precision, int emax) {
  qformat_exact f;
  f.kind = family::binary;
  f.precision = precision;
  f.emax = emax;
  f.integer_bits = 0;
  f.fraction_bits = 0;
  f.rnd = rounding::even;
  return f;
}

int qformat_exact::exponent_bits() const {
  int k = 1;
  while ((1L << (k - 1)) - 1 < emax && k < 32) ++k;
  return k;
}

int qformat_exact::storage_bits() const {
  if (binary()) return total_bits();
  return total_bits() <= 16 ? 16 : (total_bits() <= 32 ? 32 : 64);
}

std::string qformat_exact::name() const {
  if (binary()) {
    if (precision == 53 && emax == 1023) return "f64";
    if (precision == 24 && emax == 127) return "f32";
    if (precision == 11 && emax == 15) return "f16";
    if (precision == 8 && emax == 127) return "bf16";
    return "binary(p=" + std::to_string(precision) + ", emax=" + std::to_string(emax) + ")";
  }
  std::string s = "q" + std::to_string(integer_bits) + "." + std::to_string(fraction_bits);
  if (rnd != rounding::nearest) s += std::string(":") + to_string(rnd);
  if (ovf != overflow::saturate) s += std::string(":") + to_string(ovf);
  return s;
}

rational qformat_exact::lsb() const {
  return binary() ? pow2(emin() + 1 - precision) : pow2(-fraction_bits);
}

rational qformat_exact::lowest() const {
  return binary() ? rational(-highest()) : -pow2(integer_bits);
}
rational qformat_exact::highest() const {
  if (binary()) return (2 - pow2(1 - precision)) * pow2(emax);
  return pow2(integer_bits) - lsb();
}

rational qformat_exact::accumulator_highest() const {
  if (binary()) return highest();
  return (pow2(accumulator_bits() - 1) - 1) * pow2(-2 * fraction_bits);
}
rational qformat_exact::accumulator_lowest() const {
  if (binary()) return lowest();
  return -pow2(accumulator_bits() - 1) * pow2(-2 * fraction_bits);
}

rational qformat_exact::round(const rational& x) const {
  if (binary()) {
    if (x == 0) return 0;
    const rational a = abs_of(x);
    // the spacing of the format at a: 2^(max(e, emin) + 1 - p)
    const int q = std::max(floor_log2(a), emin()) + 1 - precision;
    const rational r = rational(nearest_even(a * pow2(-q))) * pow2(q);
    return x < 0 ? rational(-r) : r;
  }
  const rational scaled = x * pow2(fraction_bits);
  integer r;
  switch (rnd) {
  case rounding::floor: r = floor_of(scaled); break;
  case rounding::nearest: r = floor_of(scaled + rational(1, 2)); break;
  case rounding::even: r = nearest_even(scaled); break;
  }
  return value(r);
}

rational qformat_exact::rounding_error() const {
  if (binary()) return pow2(emin() - precision);
  return rnd == rounding::floor ? lsb() : rational(lsb() / 2);
}

rational qformat_exact::unit_roundoff() const { return binary() ? pow2(-precision) : rational(0); }

rational qformat_exact::value(const integer& raw) const {
  if (!binary()) return rational(raw) * pow2(-fraction_bits);
  const int total = total_bits();
  const int k = exponent_bits();
  if (raw < 0 || raw >= (integer(1) << total))
    throw std::invalid_argument("a " + name() + " bit pattern outside 0 .. 2^" +
                                std::to_string(total) + " - 1");
  const integer mant_mask = (integer(1) << (precision - 1)) - 1;
  const integer mant = raw & mant_mask;
  const int biased = ((raw >> (precision - 1)) & ((integer(1) << k) - 1)).convert_to<int>();
  const bool negative = ((raw >> (total - 1)) & 1) != 0;
  if (biased == (1 << k) - 1)
    throw std::invalid_argument("a " + name() + " bit pattern of an infinity or NaN");
  const rational v = biased == 0 ? rational(mant) * lsb()
                                 : rational(mant + (integer(1) << (precision - 1))) *
                                       pow2(biased - emax - precision + 1);
  return negative ? rational(-v) : v;
}

integer qformat_exact::raw(const rational& x) const {
  if (!binary()) {
    const rational s = x * pow2(fraction_bits);
    const integer r = floor_of(s);
    if (rational(r) != s) throw std::invalid_argument("not on the grid of " + name());
    return r;
  }
  if (x == 0) return 0;
  if (round(x) != x || abs_of(x) > highest())
    throw std::invalid_argument("not a finite value of " + name());
  const rational a = abs_of(x);
  const int e = floor_log2(a);
  integer bits;
  if (e < emin()) {
    bits = floor_of(a / lsb()); // subnormal: exponent field 0
  } else {
    const integer mant = floor_of(a * pow2(precision - 1 - e)) - (integer(1) << (precision - 1));
    bits = (integer(e + emax) << (precision - 1)) | mant;
  }
  if (x < 0) bits |= integer(1) << (total_bits() - 1);
  return bits;
}

int qformat_exact::integer_bits_needed(const rational& lo, const rational& hi) const {
  if (binary()) return -1;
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

rational max_quadratic_at_corners(const rmatrix& P, const std::vector<interval>& box) {
  const int n = P.rows;
  if (P.cols != n || box.size() != static_cast<std::size_t>(n) || n > 30)
    throw std::invalid_argument("max_quadratic_at_corners: shapes do not match");
  const auto at = [](int i) { return static_cast<std::size_t>(i); };
  std::vector<rational> v(at(n)), pv(at(n)), ptv(at(n)); // v, P v, P' v
  for (int j = 0; j < n; ++j) v[at(j)] = box[at(j)].lo;
  rational s = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      pv[at(i)] += P(i, j) * v[at(j)];
      ptv[at(i)] += P(j, i) * v[at(j)];
    }
    s += v[at(i)] * pv[at(i)];
  }
  rational best = max_of(rational(0), s);
  const unsigned long corners = 1UL << n;
  for (unsigned long c = 1; c < corners; ++c) {
    const int j = std::countr_zero(c);                    // the coordinate the Gray code changes
    const bool high = (((c ^ (c >> 1)) >> j) & 1UL) != 0; // its new end
    const rational& to = high ? box[at(j)].hi : box[at(j)].lo;
    const rational d = to - v[at(j)];
    if (d != 0) {
      s += d * (pv[at(j)] + ptv[at(j)] + d * P(j, j));
      for (int i = 0; i < n; ++i) {
        pv[at(i)] += P(i, j) * d;
        ptv[at(i)] += P(j, i) * d;
      }
      v[at(j)] = to;
    }
    if (s > best) best = s;
  }
  return best;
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
