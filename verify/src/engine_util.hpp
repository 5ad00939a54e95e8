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

} // namespace qmpc::verify::detail
