#pragma once
// The MPC problem as a user states it (plain double data), and the typed setup errors.
// Symbols follow the formulation: n states, p inputs, q outputs, N_p prediction horizon,
// N_c control horizon.

#include <qmpc/core/step_options.hpp>

#include <Eigen/Core>

#include <cmath>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace qmpc {

template <class S>
using matrix = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
template <class S>
using vector = Eigen::Matrix<S, Eigen::Dynamic, 1>;

/// A problem that cannot be set up. `quantity` names what is wrong ("horizon.control",
/// "constraints.u_min[1]", "dual Hessian T"), what() says why.
class setup_error : public std::runtime_error {
public:
  setup_error(std::string quantity, const std::string& why)
      : std::runtime_error(quantity + ": " + why), quantity_(std::move(quantity)) {}
  [[nodiscard]] const std::string& quantity() const noexcept { return quantity_; }

private:
  std::string quantity_;
};

/// Discrete plant xm(k+1) = Am xm(k) + Bm u(k), y(k) = Cm xm(k)   (2.5.1-2.5.2)
struct plant_model {
  matrix<double> Am; // n x n
  matrix<double> Bm; // n x p
  matrix<double> Cm; // q x n
  [[nodiscard]] Eigen::Index states() const { return Am.rows(); }
  [[nodiscard]] Eigen::Index inputs() const { return Bm.cols(); }
  [[nodiscard]] Eigen::Index outputs() const { return Cm.rows(); }
};

/// Per-input (or per-output) bounds; an absent bound contributes no constraint rows.
struct constraint_limits {
  std::optional<vector<double>> du_min, du_max; // p
  std::optional<vector<double>> u_min, u_max;   // p
  std::optional<vector<double>> y_min, y_max;   // q (Wang's output constraints, an option)
};

struct solver_settings {
  int max_sweeps = 40;     ///< the seed's budget (Wang's code uses 38)
  double tolerance = 1e-7; ///< Wang's `10e-8`: stop when ||lambda - lambda_prev||^2 < tolerance
  dual_update update = dual_update::incremental; ///< how a sweep gets T(i,:) lambda
  /// Remedies beyond the seed (named in every output when set):
  double relaxation = 1;               ///< projected SOR's omega in (0, 2); 1: the seed's sweep
  stop_rule stop = stop_rule::dlambda; ///< kkt: stop on optimality (step_options.hpp)
  double kkt_tolerance = 1e-4;         ///< stop_rule::kkt's largest row residual; the polish's test
  /// each pair of opposite rows (du_min/du_max, u_min/u_max, y limits) updated together as one
  /// two-sided limit (hildreth_view::partner)
  bool two_sided = false;
  /// Why two_sided is refused beside a relaxation (the scenario's reader and the data's builder)
  static constexpr const char* two_sided_with_relaxation =
      "expected false with a relaxation (the two-sided update is not relaxed)";
  /// after the sweeps, up to this many rounds of solving the KKT system on a guessed active set,
  /// kept when it is a KKT point within kkt_tolerance (hildreth_polish); 0: none
  int polish_rounds = 0;
};

/// Options beyond the seed: all off by default, always named in output when on.
struct controller_options {
  bool warm_start = false;           ///< start the sweeps from the previous step's lambda
  bool project_applied_move = false; ///< clip the applied move to the u and du limits
  bool shift_warm_start = false;     ///< with warm_start: the previous lambda shifted by one sample
};

struct mpc_problem {
  plant_model model;
  int prediction_horizon = 10;                 ///< N_p
  int control_horizon = 3;                     ///< N_c
  vector<double> input_rate_weight;            ///< p, diagonal of W per move (2.5.43)
  std::optional<vector<double>> output_weight; ///< q, an option (identity when absent)
  constraint_limits limits;
  solver_settings solver;
  controller_options options;
};

/// The QP's constraint rows m: N_c p for each input or rate limit given, N_p q for each output
/// limit given.
inline long long constraint_row_count(const mpc_problem& pb) {
  const long long p = pb.model.inputs(), q = pb.model.outputs();
  long long m = 0;
  for (const auto* b : {&pb.limits.du_min, &pb.limits.du_max, &pb.limits.u_min, &pb.limits.u_max})
    m += b->has_value() ? pb.control_horizon * p : 0;
  for (const auto* b : {&pb.limits.y_min, &pb.limits.y_max})
    m += b->has_value() ? pb.prediction_horizon * q : 0;
  return m;
}

/// The options beyond the seed that are on, and the solver settings that differ from it, in
/// words: every output names them.
inline std::vector<std::string> options_in_force(const mpc_problem& pb) {
  std::vector<std::string> o;
  const solver_settings seed{};
  if (pb.solver.max_sweeps != seed.max_sweeps)
    o.push_back("max_sweeps = " + std::to_string(pb.solver.max_sweeps) + " (the seed: 40)");
  if (pb.solver.tolerance != seed.tolerance) {
    std::ostringstream t;
    t << "tolerance = " << pb.solver.tolerance << " (the seed: 1e-07)";
    o.push_back(t.str());
  }
  if (pb.solver.relaxation != seed.relaxation) {
    std::ostringstream t;
    t << "relaxation = " << pb.solver.relaxation << " (projected SOR; the seed: 1)";
    o.push_back(t.str());
  }
  if (pb.solver.two_sided)
    o.emplace_back("two_sided (each pair of opposite rows updated together as one two-sided "
                   "limit; the seed: row by row)");
  if (pb.solver.polish_rounds > 0) {
    std::ostringstream t;
    t << "polish_rounds = " << pb.solver.polish_rounds
      << ", kkt_tolerance = " << pb.solver.kkt_tolerance
      << " (after the sweeps, the KKT system solved on the rows with lambda > 0, kept when it "
         "is a KKT point; the seed: none)";
    o.push_back(t.str());
  }
  if (pb.solver.stop == stop_rule::kkt) {
    std::ostringstream t;
    t << "stop = kkt, kkt_tolerance = " << pb.solver.kkt_tolerance
      << " (stop when every row's KKT residual is below it; the seed: ||dlambda||^2)";
    o.push_back(t.str());
  }
  if (pb.options.warm_start)
    o.emplace_back(pb.options.shift_warm_start
                       ? "warm_start (lambda from the previous step, shifted by one sample)"
                       : "warm_start (lambda from the previous step)");
  if (pb.options.project_applied_move)
    o.emplace_back("project_applied_move (the applied move is clipped to the u and du limits)");
  if (pb.output_weight) o.emplace_back("output weights");
  return o;
}

/// Checks dimensions, horizons, weights and bounds; throws setup_error naming the quantity.
inline void validate(const mpc_problem& pb) {
  const auto& m = pb.model;
  const Eigen::Index n = m.states();
  const Eigen::Index p = m.inputs();
  const Eigen::Index q = m.outputs();
  const auto dims = [](Eigen::Index r, Eigen::Index c) {
    return std::to_string(r) + " x " + std::to_string(c);
  };
  if (n < 1 || m.Am.cols() != n)
    throw setup_error("model.A", "expected a square n x n matrix with n >= 1, got " +
                                     dims(m.Am.rows(), m.Am.cols()));
  if (m.Bm.rows() != n || p < 1)
    throw setup_error("model.B", "expected " + std::to_string(n) +
                                     " x p with p >= 1 (rows = states of A), got " +
                                     dims(m.Bm.rows(), m.Bm.cols()));
  if (m.Cm.cols() != n || q < 1)
    throw setup_error("model.C", "expected q x " + std::to_string(n) +
                                     " with q >= 1 (columns = states of A), got " +
                                     dims(m.Cm.rows(), m.Cm.cols()));
  if (!m.Am.allFinite()) throw setup_error("model.A", "entries must be finite numbers");
  if (!m.Bm.allFinite()) throw setup_error("model.B", "entries must be finite numbers");
  if (!m.Cm.allFinite()) throw setup_error("model.C", "entries must be finite numbers");
  if (pb.prediction_horizon < 1)
    throw setup_error("horizon.prediction",
                      "expected a positive integer, got " + std::to_string(pb.prediction_horizon));
  if (pb.control_horizon < 1)
    throw setup_error("horizon.control",
                      "expected a positive integer, got " + std::to_string(pb.control_horizon));
  if (pb.control_horizon > pb.prediction_horizon)
    throw setup_error("horizon.control",
                      "N_c = " + std::to_string(pb.control_horizon) +
                          " exceeds N_p = " + std::to_string(pb.prediction_horizon));
  const auto check_vector = [](const std::string& name, const vector<double>& v, Eigen::Index size,
                               bool positive) {
    if (v.size() != size)
      throw setup_error(name, "expected " + std::to_string(size) + " entries, got " +
                                  std::to_string(v.size()));
    for (Eigen::Index i = 0; i < v.size(); ++i) {
      if (!std::isfinite(v(i)))
        throw setup_error(name + "[" + std::to_string(i) + "]", "expected a finite number");
      if (positive && !(v(i) > 0))
        throw setup_error(name + "[" + std::to_string(i) + "]",
                          "weights must be positive, got " + std::to_string(v(i)));
    }
  };
  check_vector("weights.input_rate", pb.input_rate_weight, p, true);
  if (pb.output_weight) check_vector("weights.output", *pb.output_weight, q, true);
  const auto& l = pb.limits;
  const auto check_pair = [&](const std::string& lo_name, const std::optional<vector<double>>& lo,
                              const std::string& hi_name, const std::optional<vector<double>>& hi,
                              Eigen::Index size) {
    if (lo) check_vector(lo_name, *lo, size, false);
    if (hi) check_vector(hi_name, *hi, size, false);
    if (lo && hi)
      for (Eigen::Index i = 0; i < size; ++i)
        if ((*lo)(i) > (*hi)(i))
          throw setup_error(lo_name + "[" + std::to_string(i) + "]",
                            "lower bound " + std::to_string((*lo)(i)) + " exceeds " + hi_name +
                                "[" + std::to_string(i) + "] = " + std::to_string((*hi)(i)));
  };
  check_pair("constraints.du_min", l.du_min, "constraints.du_max", l.du_max, p);
  check_pair("constraints.u_min", l.u_min, "constraints.u_max", l.u_max, p);
  check_pair("constraints.y_min", l.y_min, "constraints.y_max", l.y_max, q);
  if (pb.solver.max_sweeps < 1)
    throw setup_error("solver.max_sweeps",
                      "expected a positive integer, got " + std::to_string(pb.solver.max_sweeps));
  if (!(pb.solver.tolerance > 0) || !std::isfinite(pb.solver.tolerance))
    throw setup_error("solver.tolerance", "expected a positive number");
  if ((pb.solver.polish_rounds > 0 || pb.solver.stop == stop_rule::kkt) &&
      (!(pb.solver.kkt_tolerance > 0) || !std::isfinite(pb.solver.kkt_tolerance)))
    throw setup_error("solver.kkt_tolerance", "expected a positive number");
  if (pb.solver.polish_rounds < 0 || pb.solver.polish_rounds > 100)
    throw setup_error("solver.polish_rounds", "expected an integer from 0 (none) to 100, got " +
                                                  std::to_string(pb.solver.polish_rounds));
}

} // namespace qmpc
