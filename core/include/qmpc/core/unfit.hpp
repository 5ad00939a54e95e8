#pragma once
// Why a format cannot run the controller at all: a value of the offline data it cannot hold.
// One description for every command that meets it (check, solve, report, certify): the matrix,
// the entry, the format's range and, in a Q format, the integer bits the value needs.

#include <qmpc/core/hildreth.hpp>
#include <qmpc/numerics/scalar_names.hpp>

#include <cmath>
#include <string>

namespace qmpc {

struct unfit_data {
  std::string matrix;   ///< e.g. "1 / T_ii"
  int row = 0, col = 0; ///< from 1
  double value = 0;
  double lowest = 0, highest = 0;  ///< the format's range
  int integer_bits_needed = -1;    ///< Q formats: the integer bits the value needs
  int integer_bits_available = -1; ///< Q formats: the integer bits the format has
  std::string message;             ///< the whole sentence

  /// "the offline data does not fit: <message>", as every output says it
  [[nodiscard]] std::string sentence() const { return "the offline data does not fit: " + message; }
};

/// What the core's refusal tells about the format `spec`.
inline unfit_data unfit_from(const format_range_error& e, const scalar_spec& spec) {
  unfit_data u{e.quantity(),
               static_cast<int>(e.row()) + 1,
               static_cast<int>(e.col()) + 1,
               e.value(),
               e.lowest(),
               e.highest(),
               -1,
               -1,
               e.what()};
  if (spec.kind == scalar_spec::family::fixed && std::isfinite(e.value())) {
    u.integer_bits_needed = spec.format.integer_bits_needed(e.value());
    u.integer_bits_available = spec.format.integer_bits;
    u.message += "; the value needs " + std::to_string(u.integer_bits_needed) + " integer bits, " +
                 spec.canonical_name() + " has " + std::to_string(u.integer_bits_available);
  }
  return u;
}

/// Its JSON object (Json: nlohmann::json; a template, so that this header needs no JSON
/// library).
template <class Json>
Json unfit_json(const unfit_data& u) {
  return Json{{"matrix", u.matrix},
              {"row", u.row},
              {"col", u.col},
              {"value", u.value},
              {"format_lowest", u.lowest},
              {"format_highest", u.highest},
              {"integer_bits_needed", u.integer_bits_needed},
              {"integer_bits_available", u.integer_bits_available},
              {"message", u.message}};
}

} // namespace qmpc
