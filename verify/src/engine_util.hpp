#pragma once
// Small conversions the engine's judging code shares (check.cpp, solve.cpp).

#include <qmpc/core/hildreth.hpp>
#include <qmpc/core/kkt.hpp>
#include <qmpc/verify/check.hpp>

#include <cmath>
#include <string>
#include <vector>

namespace qmpc::verify::detail {

inline double d(const R& x) { return scalar_traits<R>::to_double(x); }

inline std::vector<double> to_std(const vector<R>& v) {
  std::vector<double> out(static_cast<std::size_t>(v.size()));
  for (Eigen::Index i = 0; i < v.size(); ++i) out[static_cast<std::size_t>(i)] = d(v(i));
  return out;
}

inline kkt_residuals<double> in_double(const kkt_residuals<R>& k) {
  return {d(k.stationarity), d(k.primal_violation), d(k.dual_violation), d(k.complementarity)};
}

/// What a format that cannot hold the offline data is told: the matrix, the entry, and for a Q
/// format the integer bits the value needs against those the format has.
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

} // namespace qmpc::verify::detail
