#pragma once
// What a closed-loop run starts from (plain double data), apart from the controller itself.

#include <qmpc/core/problem.hpp>

#include <optional>

namespace qmpc {

/// Initial conditions and reference of a closed-loop run (plain double data).
struct closed_loop_setup {
  vector<double> xm0;       ///< plant state at k = 0
  vector<double> xm_prev;   ///< plant state at k = -1
  vector<double> u_prev;    ///< u(-1)
  vector<double> reference; ///< r, held over the run
  int steps = 100;
  std::optional<plant_model> plant; ///< the true plant if it differs from the model
};

} // namespace qmpc
