#pragma once
// Host side. Names of scalar formats, as the CLI and the scenario files spell them:
//   f64 f32 f16 bf16 mp50   and   qI.F[:floor|nearest|even][:saturate|wrap|checked]
// e.g. "q15.16" (round to nearest, saturate: the defaults), "q7.24:floor", "q15.16:wrap".
// Every name the parser accepts runs: Q formats through the run-time twin (qvalue.hpp).

#include <charconv>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace qmpc {

/// A scalar name that does not describe a valid format.
class scalar_name_error : public std::invalid_argument {
public:
  using std::invalid_argument::invalid_argument;
};

enum class rounding_mode : std::uint8_t { floor, nearest, even };
enum class overflow_mode : std::uint8_t { saturate, wrap, checked };

inline const char* to_string(rounding_mode r) {
  switch (r) {
  case rounding_mode::floor: return "floor";
  case rounding_mode::nearest: return "nearest";
  case rounding_mode::even: return "even";
  }
  return "?";
}
inline const char* to_string(overflow_mode o) {
  switch (o) {
  case overflow_mode::saturate: return "saturate";
  case overflow_mode::wrap: return "wrap";
  case overflow_mode::checked: return "checked";
  }
  return "?";
}

/// A Q format described at run time: what fixed<I, F, R, O> fixes at compile time.
struct qformat {
  int integer_bits = 15;
  int fraction_bits = 16;
  rounding_mode rounding = rounding_mode::nearest;
  overflow_mode overflow = overflow_mode::saturate;

  [[nodiscard]] int total_bits() const { return 1 + integer_bits + fraction_bits; }
  /// The integer bits v needs at this format's fraction bits F: the smallest I with
  /// -2^I <= v <= 2^I - 2^-F (q1.14 holds up to 2 - 2^-14, so 1.99999 needs 2); 2000 for what
  /// no I holds (an infinity, NaN). 2^I - 2^-F is a double when I + F <= 53; above, every double
  /// below 2^I is below it too.
  [[nodiscard]] int integer_bits_needed(double v) const {
    if (!std::isfinite(v)) return 2000;
    for (int bits = 0; bits < 2000; ++bits) {
      const double top = std::ldexp(1.0, bits);
      const bool below =
          bits + fraction_bits <= 53 ? v <= top - std::ldexp(1.0, -fraction_bits) : v < top;
      if (v >= -top && below) return bits;
    }
    return 2000;
  }
  /// The storage fixed<I, F> uses: the smallest of 16, 32 and 64 bits holding total_bits().
  [[nodiscard]] int storage_bits() const {
    return total_bits() <= 16 ? 16 : (total_bits() <= 32 ? 32 : 64);
  }
  /// "q15.16", with non-default policies appended: "q15.16:floor:wrap".
  [[nodiscard]] std::string name() const {
    // appended piece by piece: GCC 12 warns falsely (-Wrestrict) on "q" + std::string
    std::string s(1, 'q');
    s.append(std::to_string(integer_bits)).append(1, '.').append(std::to_string(fraction_bits));
    if (rounding != rounding_mode::nearest) s.append(1, ':').append(to_string(rounding));
    if (overflow != overflow_mode::saturate) s.append(1, ':').append(to_string(overflow));
    return s;
  }
  friend bool operator==(const qformat&, const qformat&) = default;
};

struct scalar_spec {
  enum class family { f64, f32, f16, bf16, mp50, fixed };
  family kind = family::f64;
  qformat format; ///< fixed only

  /// The one spelling scalar_traits<T>::name() gives for the same type.
  [[nodiscard]] std::string canonical_name() const {
    switch (kind) {
    case family::f64: return "f64";
    case family::f32: return "f32";
    case family::f16: return "f16";
    case family::bf16: return "bf16";
    case family::mp50: return "mp50";
    case family::fixed: break;
    }
    return format.name();
  }
};

inline constexpr std::string_view scalar_name_grammar =
    "f64, f32, f16, bf16, mp50 or qI.F[:floor|nearest|even][:saturate|wrap|checked] "
    "(for example q15.16 or q7.24:floor)";

/// A user-supplied text fit for a one-line message: control characters escaped as \xNN, at
/// most 60 characters kept.
inline std::string printable(std::string_view text) {
  std::string out;
  for (const char c : text.substr(0, 60)) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) {
      constexpr char hex[] = "0123456789abcdef";
      out += "\\x";
      out += hex[u >> 4];
      out += hex[u & 15];
    } else {
      out += c;
    }
  }
  if (text.size() > 60) out += "...";
  return out;
}

namespace detail {
inline bool parse_bits(std::string_view s, int& out) {
  if (s.empty() || s.size() > 3) return false;
  for (const char c : s)
    if (c < '0' || c > '9') return false;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc{} && ptr == s.data() + s.size();
}
} // namespace detail

/// Parses a scalar name; throws scalar_name_error with a message that says what was expected.
inline scalar_spec parse_scalar_name(std::string_view name) {
  const auto fail = [&](const std::string& why) -> scalar_spec {
    throw scalar_name_error("'" + printable(name) + "' is not a valid scalar format: " + why);
  };
  scalar_spec spec;
  if (name == "f64" || name == "double") return spec;
  if (name == "f32" || name == "float") return spec.kind = scalar_spec::family::f32, spec;
  if (name == "f16" || name == "half") return spec.kind = scalar_spec::family::f16, spec;
  if (name == "bf16" || name == "bfloat16") return spec.kind = scalar_spec::family::bf16, spec;
  if (name == "mp50" || name == "reference") return spec.kind = scalar_spec::family::mp50, spec;
  if (name.empty() || (name[0] != 'q' && name[0] != 'Q'))
    return fail("expected " + std::string(scalar_name_grammar));

  spec.kind = scalar_spec::family::fixed;
  qformat& f = spec.format;
  std::string_view rest = name.substr(1);
  const auto colon = rest.find(':');
  const std::string_view bits = rest.substr(0, colon);
  const auto dot = bits.find('.');
  if (dot == std::string_view::npos)
    return fail("expected qI.F with integer bits I and fractional bits F, for example q15.16");
  if (!detail::parse_bits(bits.substr(0, dot), f.integer_bits) ||
      !detail::parse_bits(bits.substr(dot + 1), f.fraction_bits))
    return fail("I and F must be non-negative integers, for example q15.16");
  if (f.total_bits() > 64)
    return fail("1 + " + std::to_string(f.integer_bits) + " + " + std::to_string(f.fraction_bits) +
                " = " + std::to_string(f.total_bits()) +
                " bits do not fit in the largest (64-bit) storage");

  bool seen_rounding = false;
  bool seen_overflow = false;
  while (colon != std::string_view::npos && !rest.empty()) {
    rest = rest.substr(rest.find(':') + 1);
    const auto next = rest.find(':');
    const std::string_view policy = rest.substr(0, next);
    const auto rounding = [&](rounding_mode r) {
      if (seen_rounding || seen_overflow)
        fail("the rounding policy comes once, before the overflow policy");
      f.rounding = r;
      seen_rounding = true;
    };
    const auto overflow = [&](overflow_mode o) {
      if (seen_overflow) fail("the overflow policy comes once");
      f.overflow = o;
      seen_overflow = true;
    };
    if (policy == "floor") {
      rounding(rounding_mode::floor);
    } else if (policy == "nearest") {
      rounding(rounding_mode::nearest);
    } else if (policy == "even") {
      rounding(rounding_mode::even);
    } else if (policy == "saturate") {
      overflow(overflow_mode::saturate);
    } else if (policy == "wrap") {
      overflow(overflow_mode::wrap);
    } else if (policy == "checked") {
      overflow(overflow_mode::checked);
    } else {
      return fail("unknown policy '" + printable(policy) +
                  "': expected floor, nearest or even (rounding), then saturate, wrap or "
                  "checked (overflow)");
    }
    if (next == std::string_view::npos) break;
  }
  return spec;
}

/// Every split of a word of `word_bits` bits (16, 32 or 64) into integer and fraction bits,
/// from q(W-1).0 to q0.(W-1), with the default policies.
inline std::vector<std::string> word_splits(int word_bits) {
  std::vector<std::string> names;
  for (int f = 0; f < word_bits; ++f)
    names.push_back(
        qformat{word_bits - 1 - f, f, rounding_mode::nearest, overflow_mode::saturate}.name());
  return names;
}

} // namespace qmpc
