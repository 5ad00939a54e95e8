// The remedies beyond the seed, judged by the same engine as the seed's settings: projected
// over-relaxation (solver.relaxation) and the stop test on optimality (solver.stop = "kkt").
//  - run long enough, over-relaxation reaches the exact optimum (the engine's active-set
//    solution in 50 digits) for factors below and above 1;
//  - two-sided rows update each pair of opposite rows together (hand-derived one sweep), pair
//    every limit of the quadcopter, and reach the exact optimum;
//  - a step that the KKT stop test ends is optimal to its tolerance on the exact QP, where the
//    seed's ||dlambda||^2 test ends steps that are not;
//  - the polish finds a hand-derived KKT point (a full active set leaves a row out, one change a
//  round),
//    and brings every step of the quadcopter's closed loop within 1% of the exact optimum in
//    5 sweeps, in f64, f32, q15.16 and q7.24; after one sweep from the shifted warm start with
//    its acceptance test at 1e-3, in f64, f32 and q7.24 (not q15.16), where at 1e-2 it accepts a
//    move that breaks the yaw rate limit by a third;
//  - the seed's settings are untouched: no remedy is on by default, and each is named.

#include "qmpc_test_paths.hpp"
#include "support/run_app.hpp"

#include <qmpc/core/active_set.hpp>
#include <qmpc/core/hildreth.hpp>
#include <qmpc/core/model.hpp>
#include <qmpc/core/scenario.hpp>
#include <qmpc/numerics/fixed.hpp>
#include <qmpc/reports/text.hpp>
#include <qmpc/verify/check.hpp>
#include <qmpc/verify/remedies.hpp>
#include <qmpc/verify/work.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>

namespace qmpc::test {
namespace {

using R = reference;

scenario quadcopter() {
  return load_scenario(std::string(QMPC_SCENARIO_DIR) + "/quadcopter_rate.json");
}

// A one-state scenario's text up to its solver block, which the caller completes.
std::string one_state_scenario() {
  return R"({"qmpc_scenario": 1, "model": {"A": [[1]], "B": [[1]], "C": [[1]]},
    "horizon": {"prediction": 4, "control": 2}, "weights": {"input_rate": [0.1]},
    "constraints": {"du_min": [-0.1], "du_max": [0.1]}, "reference": [1],
    "state": {"xm": [0], "xm_prev": [0], "u_prev": [0]}, "solver": )";
}

// Sweeps until every row is optimal to 1e-9, for 20000 sweeps at most.
solver_settings until_optimal(solver_settings s) {
  s.max_sweeps = 20000;
  s.stop = stop_rule::kkt;
  s.kkt_tolerance = 1e-9;
  return s;
}

// The exact optimum (active set in 50 digits) of the QP at augmented state x.
active_set_result<R> exact_optimum(const scenario& sc, const qp_structure<R>& s, const vector<R>& x,
                                   const closed_loop_setup& setup) {
  const qp_instance<R> qp =
      instantiate(s, x, matrix_cast<R>(sc.reference), matrix_cast<R>(setup.u_prev));
  const active_set_data<R> ad(qp.E, qp.M);
  return solve_active_set(ad, qp.F, qp.gamma, R(1e-30));
}

TEST(Remedies, TheSeedsSettingsAreTheDefault) {
  const solver_settings s;
  EXPECT_EQ(s.relaxation, 1.0);
  EXPECT_EQ(s.stop, stop_rule::dlambda);
  EXPECT_EQ(s.max_sweeps, 40);
  EXPECT_TRUE(options_in_force(quadcopter().problem).empty());
  scenario sc = quadcopter();
  sc.problem.solver.relaxation = 1.5;
  sc.problem.solver.stop = stop_rule::kkt;
  const std::vector<std::string> named = options_in_force(sc.problem);
  ASSERT_EQ(named.size(), 2U);
  EXPECT_NE(named[0].find("relaxation = 1.5"), std::string::npos) << named[0];
  EXPECT_NE(named[1].find("stop = kkt"), std::string::npos) << named[1];
}

// The QP at the quadcopter's state, run in f64 until its rows are optimal to 1e-9 or for
// 20000 sweeps: with omega 0.7 or 1.5 the move sequence ends within 1e-6 of the exact optimum
// (the active-set solution in 50 digits).
TEST(Remedies, OverRelaxationReachesTheExactOptimum) {
  const scenario sc = quadcopter();
  const closed_loop_setup setup = closed_loop_from(sc, 1);
  const qp_structure<R> s = build_qp<R>(sc.problem);
  const vector<R> x = augmented_state<R>(sc.problem.model, matrix_cast<R>(setup.xm0),
                                         matrix_cast<R>(setup.xm_prev));
  const active_set_result<R> opt = exact_optimum(sc, s, x, setup);
  ASSERT_EQ(opt.status, active_set_status::optimal);
  const hildreth_matrices h = make_hildreth_matrices(s);
  for (const double omega : {0.7, 1.5}) {
    solver_settings settings = until_optimal(sc.problem.solver);
    settings.relaxation = omega;
    const hildreth_data<double> data = make_hildreth_data<double>(h, settings);
    hildreth_workspace<double> ws(data.dims);
    const auto out =
        hildreth_online(data, ws, matrix_cast<double>(x), sc.reference, setup.u_prev, false);
    EXPECT_NE(out.status, hildreth_status::unconstrained_optimal) << omega;
    double worst = 0;
    for (Eigen::Index i = 0; i < ws.dU.size(); ++i)
      worst = std::max(worst, std::fabs(ws.dU(i) - scalar_traits<R>::to_double(opt.x(i))));
    EXPECT_LT(worst, 1e-6) << "omega " << omega << " after " << out.sweeps << " sweeps";
  }
}

// Every step the KKT test ends (status converged) is within its tolerance on the exact QP: no
// row violated by more than it (rounding of f64 aside). The seed's test, on the same loop with
// the same budget, ends steps whose rows are violated by far more.
TEST(Remedies, TheKktStopTestEndsOnlyOptimalSteps) {
  const double tol = 1e-6;
  scenario sc = quadcopter();
  sc.problem.solver.max_sweeps = 2000;
  verify::check_settings settings;
  settings.scalars = {"f64"};
  settings.steps = 30;
  settings.sweep_cap = 1;
  double seed_worst_converged = 0;
  {
    const verify::check_report rep = verify::run_check(sc, settings);
    for (const verify::step_metrics& s : rep.representations.at(0).per_step)
      if (s.status == hildreth_status::converged)
        seed_worst_converged = std::max(seed_worst_converged, s.kkt.primal_violation);
  }
  sc.problem.solver.stop = stop_rule::kkt;
  sc.problem.solver.kkt_tolerance = tol;
  const verify::check_report rep = verify::run_check(sc, settings);
  int converged = 0;
  for (const verify::step_metrics& s : rep.representations.at(0).per_step) {
    if (s.status != hildreth_status::converged) continue;
    ++converged;
    EXPECT_LE(s.kkt.primal_violation, tol * (1 + 1e-6)) << "step " << s.k;
  }
  EXPECT_GT(converged, 0);
  EXPECT_GT(seed_worst_converged, 10 * tol)
      << "the seed's test ends steps that are not optimal: " << seed_worst_converged;
  std::printf("largest row violation of a converged step: seed's test %.3g, KKT test %.3g (%d "
              "steps)\n",
              seed_worst_converged, tol, converged);
}

// The KKT stop test's tolerance is judged as the type holds it, like the seed's: 1e-4 is below
// q7.8's LSB (2^-8 = 0.0039) and rounds to 0, 0.01 is held as 0.0117 (3 LSB), f64 holds both.
TEST(Remedies, AKktToleranceTheTypeCannotHoldIsAWarning) {
  scenario sc =
      load_scenario(std::string(QMPC_SCENARIO_DIR) + "/wang_example_1_2_constrained.json");
  sc.problem.solver.stop = stop_rule::kkt;
  const auto warnings = [&](const char* scalar, double tol) {
    sc.problem.solver.kkt_tolerance = tol;
    verify::check_settings settings;
    settings.scalars = {scalar};
    settings.steps = 1;
    return verify::run_check(sc, settings).representations.at(0).warnings;
  };
  const std::vector<std::string> zero = warnings("q7.8", 1e-4);
  ASSERT_EQ(zero.size(), 1U);
  EXPECT_EQ(zero[0], "kkt_tolerance 0.0001 rounds to 0 in q7.8 (resolution 0.00390625): the stop "
                     "test every row's KKT residual < kkt_tolerance can never pass, every "
                     "constrained step runs the whole budget");
  const std::vector<std::string> coarse = warnings("q7.8", 0.01);
  ASSERT_EQ(coarse.size(), 1U);
  EXPECT_EQ(coarse[0], "kkt_tolerance 0.01 is represented as 0.0117188 in q7.8");
  EXPECT_TRUE(warnings("f64", 1e-4).empty());
  // with the KKT test in force the seed's tolerance (1e-7, below q7.8's LSB) is not the test
  for (const std::string& w : warnings("q7.8", 0.01))
    EXPECT_EQ(w.find("||dlambda||"), std::string::npos) << w;
  // both tolerances rounded into f32, side by side (a vectorizer once dropped the rounding)
  sc.problem.solver.tolerance = 1e-7;
  sc.problem.solver.kkt_tolerance = 1e-4;
  const auto f32 = verify::make_runner(parse_scalar_name("f32"), prepare_controller(sc.problem));
  EXPECT_EQ(f32->info().tolerance_in_type, static_cast<double>(static_cast<float>(1e-7)));
  EXPECT_EQ(f32->info().kkt_tolerance_in_type, static_cast<double>(static_cast<float>(1e-4)));
}

// The shifted warm start's map, by hand on the quadcopter (3 inputs, 3 moves, rate and input
// limits on both sides: 36 rows, blocks of 9 by move then input): each row starts from the same
// limit and input one move later; the last move's rows from zero.
TEST(Remedies, TheShiftedWarmStartMovesEachRowOneMoveEarlier) {
  const scenario sc = quadcopter();
  const controller_offline off = prepare_controller(sc.problem);
  const std::vector<row_label>& labels = off.qp.constraints.labels;
  ASSERT_EQ(labels.size(), 36U);
  const std::vector<int> from = warm_start_shift(labels);
  for (int block = 0; block < 4; ++block)
    for (int move = 0; move < 3; ++move)
      for (int input = 0; input < 3; ++input) {
        const int row = block * 9 + move * 3 + input;
        EXPECT_EQ(from[static_cast<std::size_t>(row)], move < 2 ? row + 3 : -1) << "row " << row;
      }
}

// With the shifted warm start the engine's same-budget reference starts where the controller
// does: in f64 the two follow each other to rounding level at every step, and the option is
// named.
TEST(Remedies, TheShiftedWarmStartIsJudgedOnTheSameStartingPoint) {
  scenario sc = quadcopter();
  sc.problem.options.warm_start = true;
  sc.problem.options.shift_warm_start = true;
  verify::check_settings settings;
  settings.scalars = {"f64"};
  settings.steps = 60;
  settings.sweep_cap = 1;
  const verify::check_report rep = verify::run_check(sc, settings);
  const verify::representation_check& r = rep.representations.at(0);
  EXPECT_LT(r.worst_divergence_dU, 1e-9);
  EXPECT_LT(r.worst_divergence_lambda, 1e-6);
  ASSERT_EQ(rep.options.size(), 1U);
  EXPECT_NE(rep.options[0].find("shifted by one sample"), std::string::npos) << rep.options[0];
}

// qmpc check --remedies: every setting once, the seed's first, and the seed's row holds the
// numbers the plain check gives.
// Two-sided rows, hand-derived: min x^2 - 6x (E = 2, F = -6, unconstrained x = 3) with -1 <= x
// <= 1, M = [1; -1], gamma = [1; 1]: T = [1/2 -1/2; -1/2 1/2], K = gamma - M x_unc = [-2; 4],
// the optimum x = 1 with lambda = (4, 0). From the wrong side (lambda = (0, 3), a warm start),
// the seed's row-by-row sweep first overshoots: row 1 sees w = -2 - 3/2, lambda_1 = 7, then row
// 2 sees w = 4 - 7/2 > 0, lambda_2 = 0; the pair's update puts (4, 0) in one sweep.
TEST(Remedies, TwoSidedRowsUpdateAPairTogether) {
  hildreth_data<double> d;
  d.dims = {1, 1, 1, 1, 2};
  d.Kx = {0, 0};
  d.Kr = {3};
  d.M = {1, -1};
  d.g0 = {1, 1};
  d.Gu = {0, 0};
  d.Gx = {0, 0, 0, 0};
  d.Tdual = {0.5, -0.5, -0.5, 0.5};
  d.neg_diag = {-0.5, -0.5};
  d.inv_diag = {2, 2};
  d.EinvMt = {0.5, -0.5};
  d.tolerance = 1e-12;
  d.max_sweeps = 1;
  const vector<double> x = vector<double>::Zero(2), r = vector<double>::Constant(1, 1.0),
                       u = vector<double>::Zero(1);
  hildreth_workspace<double> ws(d.dims);
  ws.lambda << 0, 3;
  (void)hildreth_online(d, ws, x, r, u, true);
  EXPECT_EQ(ws.lambda(0), 7.0);
  EXPECT_EQ(ws.lambda(1), 0.0);
  d.pair_up({1, 0});
  ws.lambda << 0, 3;
  (void)hildreth_online(d, ws, x, r, u, true);
  EXPECT_EQ(ws.lambda(0), 4.0);
  EXPECT_EQ(ws.lambda(1), 0.0);
  EXPECT_EQ(ws.dU(0), 1.0);
  // from the other side of the box (unconstrained x = -3): the lower row, lambda = (0, 4)
  d.Kr = {-3};
  ws.lambda << 3, 0;
  (void)hildreth_online(d, ws, x, r, u, true);
  EXPECT_EQ(ws.lambda(0), 0.0);
  EXPECT_EQ(ws.lambda(1), 4.0);
  EXPECT_EQ(ws.dU(0), -1.0);
}

// The pairs of the quadcopter's rows: each rate limit with its opposite rate limit, each input
// limit with its opposite input limit (the first move's rate and input rows have the same M
// row; the order keeps them apart), every row paired. Run long enough, two-sided rows reach the
// exact optimum.
TEST(Remedies, TwoSidedRowsPairEveryLimitAndReachTheExactOptimum) {
  const scenario sc = quadcopter();
  const qp_structure<R> s = build_qp<R>(sc.problem);
  const hildreth_matrices h = make_hildreth_matrices(s);
  const std::vector<int> partner = opposite_rows(h.M);
  ASSERT_EQ(partner.size(), 36U);
  for (int i = 0; i < 36; ++i) {
    const int o = partner[static_cast<std::size_t>(i)];
    ASSERT_GE(o, 0) << i;
    EXPECT_EQ(partner[static_cast<std::size_t>(o)], i);
    EXPECT_EQ(o, i < 9 ? i + 9 : i < 18 ? i - 9 : i < 27 ? i + 9 : i - 9) << i;
    EXPECT_TRUE((h.M.row(i) + h.M.row(o)).isZero(0)) << i;
  }
  const closed_loop_setup setup = closed_loop_from(sc, 1);
  const vector<R> x = augmented_state<R>(sc.problem.model, matrix_cast<R>(setup.xm0),
                                         matrix_cast<R>(setup.xm_prev));
  const active_set_result<R> opt = exact_optimum(sc, s, x, setup);
  ASSERT_EQ(opt.status, active_set_status::optimal);
  solver_settings settings = until_optimal(sc.problem.solver);
  settings.two_sided = true;
  const hildreth_data<double> data = make_hildreth_data<double>(h, settings);
  ASSERT_EQ(data.partner, partner);
  hildreth_workspace<double> ws(data.dims);
  const auto out =
      hildreth_online(data, ws, matrix_cast<double>(x), sc.reference, setup.u_prev, false);
  EXPECT_EQ(out.status, hildreth_status::converged);
  double worst = 0;
  for (Eigen::Index i = 0; i < ws.dU.size(); ++i)
    worst = std::max(worst, std::fabs(ws.dU(i) - scalar_traits<R>::to_double(opt.x(i))));
  EXPECT_LT(worst, 1e-6) << "after " << out.sweeps << " sweeps";
  for (int i = 0; i < 36; ++i) // at most one multiplier of a pair is positive
    EXPECT_FALSE(ws.lambda(i) > 0 && ws.lambda(partner[static_cast<std::size_t>(i)]) > 0) << i;
}

// min 1/2 |x - (2, 2)|^2 subject to x1 <= 1, x2 <= 1, x1 + x2 <= 3: T = M M' = [1 0 1; 0 1 1;
// 1 1 2] (rank 2), K = gamma - M x_unc = (-1, -1, -1); the optimum x = (1, 1), lambda = (1, 1, 0).
// From the sweeps' lambda = (0.2, 0.1, 0.5) the guess, largest first, is rows 3, 1 (row 2 does not
// fit: A holds at most nu = 2 rows): lambda_A = (0, 1), row 2 violated (slack -1). Round 2: rows
// 2, 3 (row 1 left out: A is full), lambda = (1, 0), row 1 violated. Round 3: rows 1, 2, lambda =
// (1, 1), row 3's slack 1: the KKT point. With two rounds the sweeps' lambda stays.
template <class T>
void polish_hand_derived() {
  hildreth_view<T> v{};
  v.dims = {1, 1, 1, 2, 3};
  const std::vector<T> Tm = {T(1), T(0), T(1), T(0), T(1), T(1), T(1), T(1), T(2)};
  v.Tdual = Tm.data();
  // M (3 x 2) and E^-1 M' = M' (2 x 3), row-major: what the check of the roundings reads
  const std::vector<T> M = {T(1), T(0), T(0), T(1), T(1), T(1)};
  const std::vector<T> EinvMt = {T(1), T(0), T(1), T(0), T(1), T(1)};
  v.M = M.data();
  v.EinvMt = EinvMt.data();
  v.kkt_tolerance = scalar_traits<T>::from_double(1e-3);
  v.polish_pivot = scalar_traits<T>::from_double(1e-3);
  std::vector<T> K = {T(-1), T(-1), T(-1)}, lambda(3), x_unc = {T(2), T(2)};
  std::vector<T> work(static_cast<std::size_t>(polish_work_size(v.dims)));
  std::vector<int> rows(static_cast<std::size_t>(polish_rows_size(v.dims)));
  std::vector<typename scalar_traits<T>::accumulator> sums(3);
  const hildreth_buffers<T> b{x_unc.data(), K.data(),    lambda.data(), nullptr,
                              nullptr,      work.data(), rows.data(),   sums.data()};
  no_trace none;
  const auto start = [&] {
    lambda = {scalar_traits<T>::from_double(0.2), scalar_traits<T>::from_double(0.1),
              scalar_traits<T>::from_double(0.5)};
  };
  start();
  v.polish_rounds = 2;
  EXPECT_FALSE(hildreth_polish(v, b, none));
  EXPECT_EQ(lambda[2], scalar_traits<T>::from_double(0.5)) << "the sweeps' lambda stays";
  start();
  v.polish_rounds = 3;
  ASSERT_TRUE(hildreth_polish(v, b, none));
  EXPECT_EQ(lambda[0], T(1));
  EXPECT_EQ(lambda[1], T(1));
  EXPECT_EQ(lambda[2], T(0));
}

TEST(Remedies, PolishFindsTheHandDerivedKktPoint) {
  polish_hand_derived<double>();
  polish_hand_derived<float>();
  polish_hand_derived<fixed<15, 16>>();
}

// The check of the roundings, by hand: one row, lambda_A = (L), T = (1), K = (-L), so that the
// computed slack is exactly 0; M = E^-1 M' = (1), x_unc = (L). Then S = 2L, D = 2L and the bound
// e = (a + 2) epsilon (S + |M| D) = 12 epsilon L: the point is clear when 12 epsilon L is below
// the tolerance (2^-10 here), as an active row and as any other.
template <class T>
bool clear_of_rounding_at(double L, bool active) {
  hildreth_view<T> v{};
  v.dims = {1, 0, 1, 1, 1};
  const T one = T(1);
  const T lambda = scalar_traits<T>::from_double(L);
  const std::vector<T> Tm = {one}, M = {one}, EinvMt = {one};
  std::vector<T> K = {-lambda}, x_unc = {lambda};
  v.Tdual = Tm.data();
  v.M = M.data();
  v.EinvMt = EinvMt.data();
  v.kkt_tolerance = scalar_traits<T>::from_double(std::ldexp(1.0, -10));
  const hildreth_buffers<T> b{x_unc.data(), K.data(), nullptr, nullptr,
                              nullptr,      nullptr,  nullptr, nullptr};
  const std::vector<int> A = {active ? 0 : -1}, in_A = {active ? 1 : 0};
  const std::vector<T> lA = {lambda}, s = {T(0)};
  std::vector<T> D(1);
  return polish_clear_of_rounding(v, b, A.data(), in_A.data(), lA.data(), active ? 1 : 0, s.data(),
                                  D.data());
}

TEST(Remedies, PolishKeepsOnlyAKktPointClearOfItsRoundings) {
  // float, epsilon 2^-23: 12 epsilon L < 2^-10 exactly when L < 2^13 / 12 = 682.7
  EXPECT_TRUE(clear_of_rounding_at<float>(512, true));
  EXPECT_FALSE(clear_of_rounding_at<float>(1024, true));
  // double, epsilon 2^-52: L < 2^42 / 12 = 3.67e11
  EXPECT_TRUE(clear_of_rounding_at<double>(std::ldexp(1.0, 38), true));
  EXPECT_FALSE(clear_of_rounding_at<double>(std::ldexp(1.0, 39), true));
  // a row outside A needs s - e > -tolerance: with a = 0 the bound is 2 epsilon (|K| + |M| |x_unc|)
  // = 4 epsilon L (float: clear below L = 2^13 / 4 = 2048)
  EXPECT_TRUE(clear_of_rounding_at<float>(1024, false));
  EXPECT_FALSE(clear_of_rounding_at<float>(4096, false));
}

// The goal of the remedies: the applied move within 1% of the exact optimum (the engine's
// active-set solution in 50 digits) on every step of the built-in closed loop, within the budget.
// The seed misses it by far; 5 sweeps and the polish reach it in f64, f32, q15.16 and q7.24
// (q23.8, 8 fractional bits, does not).
TEST(Remedies, PolishBringsEveryStepWithinOnePercentInFiveSweeps) {
  const scenario sc = quadcopter();
  verify::check_settings settings;
  settings.scalars = {"f64", "f32", "q15.16", "q7.24", "q23.8"};
  settings.sweep_cap = 200;
  const std::vector<verify::remedy> all = verify::default_remedies(sc);
  const auto named = [&](const std::string& name) {
    const auto it = std::find_if(all.begin(), all.end(),
                                 [&](const verify::remedy& r) { return r.name == name; });
    if (it == all.end()) throw std::runtime_error("no remedy named " + name);
    return *it;
  };
  const verify::remedy polish = named("5 sweeps, polish");
  EXPECT_EQ(polish.solver.max_sweeps, 5);
  EXPECT_GT(polish.solver.polish_rounds, 0);
  const auto results = verify::compare_remedies(sc, settings, {named("seed"), polish}, 2);
  ASSERT_EQ(results.size(), 2U);
  const verify::check_report& seed = results[0].report;
  const verify::check_report& polished = results[1].report;
  ASSERT_GT(polished.constrained_steps, 20);
  for (std::size_t i = 0; i < settings.scalars.size(); ++i) {
    const verify::representation_check& s = seed.representations[i];
    const verify::representation_check& p = polished.representations[i];
    EXPECT_GT(s.worst_move_error, 1.0) << s.scalar << ": the seed misses by more than the limit";
    if (p.scalar == "q23.8") {
      EXPECT_GT(p.worst_move_error, 0.01) << p.scalar;
      continue;
    }
    EXPECT_LE(p.worst_move_error, 0.01) << p.scalar;
    const auto constrained = std::count_if(p.per_step.begin(), p.per_step.end(), [](const auto& m) {
      return m.status != hildreth_status::unconstrained_optimal;
    });
    EXPECT_EQ(p.polished_steps, constrained) << p.scalar << ": every constrained step polished";
    EXPECT_LE(p.sweeps.max, 5) << p.scalar;
  }
  EXPECT_LT(polished.representations[0].worst_move_error, 1e-9) << "f64: the exact optimum";
  EXPECT_LT(polished.representations[0].worst_kkt.primal_violation, 1e-9);
}

// One sweep from the shifted warm start and the polish at 1e-3: every step within 1% in f64, f32
// and q7.24; in q15.16 the polish is not accepted on some constrained steps (its own rounding, and
// rounds spent on two parallel rows) and the answer is the one sweep's, far from the optimum
// (shown, not hidden).
TEST(Remedies, OneSweepAndAFinerPolishFromTheShiftedWarmStart) {
  const scenario sc = quadcopter();
  verify::check_settings settings;
  settings.scalars = {"f64", "f32", "q7.24", "q15.16"};
  settings.sweep_cap = 200;
  const std::vector<verify::remedy> all = verify::default_remedies(sc);
  const auto it = std::find_if(all.begin(), all.end(), [](const verify::remedy& r) {
    return r.name == "1 sweep, polish 1e-3, shifted warm";
  });
  ASSERT_NE(it, all.end());
  EXPECT_EQ(it->solver.max_sweeps, 1);
  EXPECT_EQ(it->solver.kkt_tolerance, 1e-3);
  EXPECT_TRUE(it->options.warm_start && it->options.shift_warm_start);
  // the same with the acceptance test at 1e-2: the polish takes a point that breaks the yaw rate
  // limit (0.03) by a third of it
  verify::remedy coarse = *it;
  coarse.solver.kkt_tolerance = 1e-2;
  const auto results = verify::compare_remedies(sc, settings, {*it, coarse}, 2);
  ASSERT_EQ(results.size(), 2U);
  ASSERT_EQ(results[1].report.representations.size(), 4U);
  const verify::representation_check& coarse_f64 = results[1].report.representations[0];
  EXPECT_EQ(coarse_f64.scalar, "f64");
  EXPECT_GT(coarse_f64.worst_du.fraction, 0.3) << "f64 at 1e-2";
  EXPECT_GT(coarse_f64.worst_move_error, 0.3) << "f64 at 1e-2";
  const verify::check_report& r = results[0].report;
  ASSERT_GT(r.constrained_steps, 20);
  ASSERT_EQ(r.representations.size(), 4U);
  for (const verify::representation_check& c : r.representations) {
    ASSERT_FALSE(c.unfit.has_value()) << c.scalar;
    const auto constrained = std::count_if(c.per_step.begin(), c.per_step.end(), [](const auto& m) {
      return m.status != hildreth_status::unconstrained_optimal;
    });
    EXPECT_GT(constrained, 20) << c.scalar;
    if (c.scalar == "q15.16") {
      EXPECT_LT(c.polished_steps, constrained) << c.scalar;
      EXPECT_GT(c.worst_move_error, 1.0) << c.scalar << ": one sweep misses by more than the limit";
      continue;
    }
    EXPECT_EQ(c.polished_steps, constrained) << c.scalar << ": every constrained step polished";
    EXPECT_LE(c.worst_move_error, 0.01) << c.scalar;
  }
  EXPECT_LT(r.representations[0].worst_move_error, 1e-9) << "f64: the exact optimum";
}

TEST(Remedies, PolishIsNamedAndItsRoundsAreChecked) {
  const std::string base = one_state_scenario();
  const scenario sc = parse_scenario(base + R"({"polish_rounds": 7}})", "polish.json");
  EXPECT_EQ(sc.problem.solver.polish_rounds, 7);
  const std::vector<std::string> named = options_in_force(sc.problem);
  ASSERT_EQ(named.size(), 1U);
  EXPECT_EQ(named[0].rfind("polish_rounds = 7", 0), 0U) << named[0];
  for (const char* bad :
       {R"({"polish_rounds": -1}})", R"({"polish_rounds": 101}})", R"({"polish_rounds": "5"}})"}) {
    try {
      (void)parse_scenario(base + bad, "polish.json");
      ADD_FAILURE() << "accepted " << bad;
    } catch (const scenario_error& e) {
      EXPECT_NE(std::string(e.what()).find("polish.json: solver.polish_rounds"), std::string::npos)
          << e.what();
    }
  }
}

TEST(Remedies, TwoSidedRowsAreNamedAndRefusedWithARelaxation) {
  const std::string base = one_state_scenario();
  const scenario sc = parse_scenario(base + R"({"two_sided": true}})", "two.json");
  EXPECT_TRUE(sc.problem.solver.two_sided);
  const std::vector<std::string> named = options_in_force(sc.problem);
  ASSERT_EQ(named.size(), 1U);
  EXPECT_EQ(named[0].rfind("two_sided", 0), 0U) << named[0];
  try {
    (void)parse_scenario(base + R"({"two_sided": true, "relaxation": 1.5}})", "two.json");
    ADD_FAILURE() << "accepted";
  } catch (const scenario_error& e) {
    EXPECT_NE(std::string(e.what()).find("solver.two_sided"), std::string::npos) << e.what();
  }
  // and by the data's builder, with the same words, where the settings come from elsewhere
  solver_settings both = sc.problem.solver;
  both.relaxation = 1.5;
  const hildreth_matrices h = make_hildreth_matrices(build_qp<R>(sc.problem));
  try {
    (void)make_hildreth_data<double>(h, both);
    ADD_FAILURE() << "accepted";
  } catch (const setup_error& e) {
    EXPECT_NE(std::string(e.what()).find(solver_settings::two_sided_with_relaxation),
              std::string::npos)
        << e.what();
  }
}

TEST(Remedies, CheckComparesThemSideBySide) {
  const std::string file = std::string(QMPC_SCENARIO_DIR) + "/quadcopter_rate.json";
  const outcome o =
      run_qmpc({"check", file, "--remedies", "--steps", "3", "--sweep-cap", "50", "--json"});
  ASSERT_EQ(o.code, 0) << o.err;
  const nlohmann::json j = nlohmann::json::parse(o.out);
  ASSERT_EQ(j.size(), verify::default_remedies(quadcopter()).size());
  EXPECT_EQ(j[0].at("setting"), "seed");
  EXPECT_TRUE(j[0].at("options").empty());
  const outcome plain =
      run_qmpc({"check", file, "--scalar", "f64", "--steps", "3", "--sweep-cap", "50", "--json"});
  ASSERT_EQ(plain.code, 0) << plain.err;
  const nlohmann::json p = nlohmann::json::parse(plain.out);
  const nlohmann::json& seed = j[0].at("representations").at(0);
  EXPECT_EQ(seed.at("scalar"), "f64");
  EXPECT_EQ(seed.at("worst_move_error"), p.at("representations")[0].at("worst_move_error"));
  EXPECT_EQ(seed.at("budget_hits"), p.at("representations")[0].at("budget_hits"));
  for (std::size_t i = 1; i < j.size(); ++i)
    EXPECT_FALSE(j[i].at("options").empty()) << j[i].at("setting") << ": a remedy is named";
  const outcome text = run_qmpc({"check", file, "--remedies", "--steps", "3", "--sweep-cap", "50"});
  ASSERT_EQ(text.code, 0) << text.err;
  EXPECT_NE(text.out.find("relaxation 1.5"), std::string::npos) << text.out;
}

// A measured step cost (qmpc check --remedies --target) is shown beside the setting it belongs
// to, in the text and in JSON; without a measurement neither shows one.
TEST(Remedies, AMeasuredStepCostIsShownBesideItsSetting) {
  verify::check_settings settings;
  settings.scalars = {"q15.16"};
  settings.steps = 3;
  settings.sweep_cap = 50;
  const std::vector<verify::remedy> all = verify::default_remedies(quadcopter());
  std::vector<verify::remedy_result> r = verify::compare_remedies(
      quadcopter(), settings, {all[0], all[4]}); // the seed, two-sided rows
  ASSERT_EQ(r[1].setting.name, "two-sided rows");
  const std::string plain = reports::to_text(r);
  EXPECT_EQ(plain.find("instructions"), std::string::npos) << plain;
  EXPECT_EQ(plain.find("us (model)"), std::string::npos) << plain;
  // without a measurement the caption says how to get one, naming every target
  EXPECT_NE(plain.find("--target (cortex-m0plus, cortex-m3, cortex-m4f, cortex-m7) adds each "
                       "setting's exact instruction count and modelled time"),
            std::string::npos)
      << plain;
  EXPECT_TRUE(verify::to_json(r)[1].at("target_cost").is_null());
  r[0].cost = verify::remedy_cost{"cortex-m4f", "q15.16", 471230, 500000.5, 168, 2976.2, true};
  r[1].cost = verify::remedy_cost{"cortex-m4f", "q15.16", 457890, 480000.25, 168, 2857.1, false};
  const std::string text = reports::to_text(r);
  const std::size_t seed_line = text.find("\nseed ");
  const std::size_t two_line = text.find("\ntwo-sided rows ");
  ASSERT_NE(seed_line, std::string::npos) << text;
  ASSERT_NE(two_line, std::string::npos) << text;
  EXPECT_NE(text.substr(seed_line, text.find('\n', seed_line + 1) - seed_line).find("471230"),
            std::string::npos)
      << text;
  EXPECT_NE(
      text.substr(two_line, text.find('\n', two_line + 1) - two_line).find("457890 (bits differ)"),
      std::string::npos)
      << text;
  EXPECT_NE(text.find("on cortex-m4f (QEMU) in q15.16"), std::string::npos) << text;
  // the modelled time (500000.5 and 480000.25 cycles at 168 MHz), on the line of its setting
  EXPECT_NE(text.substr(seed_line, text.find('\n', seed_line + 1) - seed_line).find(" 2976"),
            std::string::npos)
      << text;
  EXPECT_NE(text.substr(two_line, text.find('\n', two_line + 1) - two_line).find(" 2857"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("timing tables, at a clock of 168 MHz."), std::string::npos) << text;
  const nlohmann::json j = verify::to_json(r);
  EXPECT_EQ(j[1].at("target_cost").at("instructions"), 457890);
  EXPECT_EQ(j[1].at("target_cost").at("clock_mhz"), 168);
  EXPECT_EQ(j[1].at("target_cost").at("step_us_modelled"), 2857.1);
  EXPECT_EQ(j[1].at("target_cost").at("bits_match"), false);
  EXPECT_EQ(j[0].at("target_cost").at("target"), "cortex-m4f");
  // --target belongs to --remedies, and names a target
  const std::string file = std::string(QMPC_SCENARIO_DIR) + "/quadcopter_rate.json";
  for (const auto& [args, says] :
       {std::pair{std::vector<std::string>{"check", file, "--target", "cortex-m4f"},
                  "--target: expected --remedies"},
        std::pair{std::vector<std::string>{"check", file, "--remedies", "--target", "m9"},
                  "--target: expected"}}) {
    const outcome o = run_qmpc(args);
    EXPECT_EQ(o.code, 2) << o.err;
    EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err;
    EXPECT_NE(o.err.find(says), std::string::npos) << o.err;
  }
}

// check --remedies runs one check per setting (compare_remedies), each with its own reference
// loop and run-on to the sweep cap, at that setting's cost per QP: its bound is the sum of those
// checks' bounds (2 loops each with one representation), well above the seed's check with one
// representation per setting (a ninth of it on the quadcopter).
TEST(Remedies, TheirBoundCountsEachSettingsOwnCheck) {
  const scenario sc = load_scenario(std::string(QMPC_SCENARIO_DIR) + "/quadcopter_rate.json");
  verify::check_settings s;
  s.scalars = {"f64"};
  const std::vector<verify::remedy> remedies = verify::default_remedies(sc);
  const verify::work_estimate w = verify::estimate_remedies(sc, s, remedies, false);
  EXPECT_EQ(w.loops, 2 * remedies.size());
  EXPECT_EQ(w.steps, 2 * remedies.size() * 150);
  const double seed = verify::estimate_check(sc, s, 1).macs;
  double sum = 0;
  for (const verify::remedy& r : remedies) {
    const double one = verify::estimate_check(verify::with_remedy(sc, r), s, 1).macs;
    sum += one;
    if (r.name == "polish") {
      EXPECT_GT(one, seed) << "the polish's rounds cost more";
    }
  }
  EXPECT_EQ(w.macs, sum);
  EXPECT_GT(w.macs, 5 * verify::estimate_check(sc, s, remedies.size()).macs);
  // measured on a target: each setting's loop recorded on the host too
  const verify::work_estimate measured = verify::estimate_remedies(sc, s, remedies, true);
  EXPECT_EQ(measured.loops, 3 * remedies.size());
  const outcome refused =
      run_qmpc({"check", std::string(QMPC_SCENARIO_DIR) + "/quadcopter_rate.json", "--remedies",
                "--max-work", "1"});
  EXPECT_EQ(refused.code, 2);
  EXPECT_NE(refused.err.find("in " + std::to_string(2 * remedies.size()) + " closed loops (" +
                             std::to_string(300 * remedies.size()) + " steps)"),
            std::string::npos)
      << refused.err;
}

} // namespace
} // namespace qmpc::test
