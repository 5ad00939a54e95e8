#pragma once
// Whether a solver tolerance is representable and meaningful in a type, in words.

#include <qmpc/numerics/scalar_traits.hpp>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

namespace qmpc {

struct tolerance_in_type {
  double value = 0; ///< the tolerance after rounding into the type
  std::vector<std::string> warnings;
};

/// The stop test compares a value of T against the tolerance rounded into T: say when that
/// rounding makes the test impossible (0) or changes the tolerance by more than 1%.
template <scalar T>
tolerance_in_type check_tolerance(double tolerance) {
  tolerance_in_type out;
  out.value = scalar_traits<T>::to_double(scalar_traits<T>::from_double(tolerance));
  std::ostringstream w;
  if (out.value == 0.0) {
    w << "tolerance " << tolerance << " rounds to 0 in " << scalar_traits<T>::name()
      << " (resolution " << scalar_traits<T>::resolution()
      << "): the stop test ||dlambda||^2 < tolerance can never pass, every constrained step "
         "runs the whole budget";
  } else if (std::fabs(out.value - tolerance) > 0.01 * tolerance) {
    w << "tolerance " << tolerance << " is represented as " << out.value << " in "
      << scalar_traits<T>::name();
  }
  if (!w.str().empty()) out.warnings.push_back(w.str());
  return out;
}

} // namespace qmpc
