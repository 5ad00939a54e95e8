#pragma once
// Names of scalar formats, as the CLI and the scenario files spell them:
//   f64 f32 f16 bf16 mp50   and   qI.F[:floor|nearest|even][:saturate|wrap|checked]
// e.g. "q15.16" (round to nearest, saturate: the defaults), "q7.24:floor", "q15.16:wrap".

#include <charconv>
#include <stdexcept>
#include <string>
#include <string_view>

namespace qmpc {

/// A scalar name that does not describe a valid format.
class scalar_name_error : public std::invalid_argument {
public:
  using std::invalid_argument::invalid_argument;
};

struct scalar_spec {
  enum class family { f64, f32, f16, bf16, mp50, fixed };
  family kind = family::f64;
  int integer_bits = 0;  ///< fixed only
  int fraction_bits = 0; ///< fixed only
  std::string rounding = "nearest";
  std::string overflow = "saturate";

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
    std::string s = "q" + std::to_string(integer_bits) + "." + std::to_string(fraction_bits);
    if (rounding != "nearest") s += ":" + rounding;
    if (overflow != "saturate") s += ":" + overflow;
    return s;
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
  std::string_view rest = name.substr(1);
  const auto colon = rest.find(':');
  const std::string_view bits = rest.substr(0, colon);
  const auto dot = bits.find('.');
  if (dot == std::string_view::npos)
    return fail("expected qI.F with integer bits I and fractional bits F, for example q15.16");
  if (!detail::parse_bits(bits.substr(0, dot), spec.integer_bits) ||
      !detail::parse_bits(bits.substr(dot + 1), spec.fraction_bits))
    return fail("I and F must be non-negative integers, for example q15.16");
  const int total = 1 + spec.integer_bits + spec.fraction_bits;
  if (total > 64)
    return fail("1 + " + std::to_string(spec.integer_bits) + " + " +
                std::to_string(spec.fraction_bits) + " = " + std::to_string(total) +
                " bits do not fit in the largest (64-bit) storage");

  bool seen_rounding = false;
  bool seen_overflow = false;
  while (colon != std::string_view::npos && !rest.empty()) {
    rest = rest.substr(rest.find(':') + 1);
    const auto next = rest.find(':');
    const std::string_view policy = rest.substr(0, next);
    if (policy == "floor" || policy == "nearest" || policy == "even") {
      if (seen_rounding || seen_overflow)
        return fail("the rounding policy comes once, before the overflow policy");
      spec.rounding = std::string(policy);
      seen_rounding = true;
    } else if (policy == "saturate" || policy == "wrap" || policy == "checked") {
      if (seen_overflow) return fail("the overflow policy comes once");
      spec.overflow = std::string(policy);
      seen_overflow = true;
    } else {
      return fail("unknown policy '" + printable(policy) +
                  "': expected floor, nearest or even (rounding), then saturate, wrap or "
                  "checked (overflow)");
    }
    if (next == std::string_view::npos) break;
  }
  return spec;
}

} // namespace qmpc
