#pragma once
// `qmpc solve`: the QP at a scenario's state, solved in each named representation and judged
// on the exact (reference) QP.

#include <qmpc/core/kkt.hpp>
#include <qmpc/core/scenario.hpp>
#include <qmpc/numerics/fixed_events.hpp>

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace qmpc::cli {

struct solve_result {
  std::string scalar;
  std::string status;
  bool converged = false; ///< the stop test passed, or the unconstrained optimum was feasible
  int sweeps = 0;
  double last_dlambda2 = 0;
  double tolerance_in_type = 0; ///< the solver tolerance after rounding into the type
  std::vector<double> dU;
  std::vector<double> lambda;
  kkt_residuals<double> kkt{};
  std::string worst_row; ///< the row with the largest primal violation, if any
  fixed_event_counts events;
  std::vector<std::string> warnings;
};

struct exact_qp {
  matrix<double> E;
  vector<double> F;
  matrix<double> M;
  vector<double> gamma;
  std::vector<std::string> row_names;
};

struct solve_report {
  std::string file;
  std::string name;
  Eigen::Index inputs = 0;
  std::vector<std::string> options; ///< options beyond the seed that are in force, named
  exact_qp qp;
  std::vector<solve_result> results;
};

/// Solves the scenario's QP in each scalar (names as the CLI spells them). Throws
/// scalar_name_error for an unknown name and setup_error when a format cannot hold the data.
solve_report run_solve(const scenario& sc, const std::vector<std::string>& scalars);

/// The --json form: an array with one object per representation.
nlohmann::json to_json(const solve_report& r);

/// The human form: a table and the warnings.
std::string to_text(const solve_report& r);

} // namespace qmpc::cli
