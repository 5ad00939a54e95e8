// The MPC of core/ against hand-derived values, textbook values (Wang 2009, Example 1.2),
// direct simulation of the augmented model, and manufactured QPs with known solutions.

#include "support/problems.hpp"
#include "support/seed.hpp"

#include <qmpc/core/controller.hpp>
#include <qmpc/core/hildreth.hpp>
#include <qmpc/core/qp.hpp>
#include <qmpc/numerics/qvalue.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <string>

namespace qmpc::test {
namespace {

// Example 1.2: a = 0.8, b = 0.1, c = 1. By hand: C A^k B = 0.5 (1 - 0.8^(k+1)) and
// C A^k = [4 (1 - 0.8^k), 1].
TEST(Prediction, MatchesHandDerivedExample1_2) {
  const mpc_problem pb = wang_example_1_2(10.0);
  const auto a = augment<double>(pb.model);
  EXPECT_EQ(a.A, (matrix<double>(2, 2) << 0.8, 0.0, 0.8, 1.0).finished());
  EXPECT_EQ(a.B, (matrix<double>(2, 1) << 0.1, 0.1).finished());
  EXPECT_EQ(a.C, (matrix<double>(1, 2) << 0.0, 1.0).finished());
  const auto pm = predict<double>(a, 10, 4);
  ASSERT_EQ(pm.P.rows(), 10);
  ASSERT_EQ(pm.H.cols(), 4);
  for (int i = 0; i < 10; ++i) {
    EXPECT_NEAR(pm.P(i, 0), 4.0 * (1.0 - std::pow(0.8, i + 1)), 1e-14);
    EXPECT_EQ(pm.P(i, 1), 1.0);
    for (int j = 0; j < 4; ++j) {
      const double want = i >= j ? 0.5 * (1.0 - std::pow(0.8, i - j + 1)) : 0.0;
      EXPECT_NEAR(pm.H(i, j), want, 1e-14) << i << "," << j;
    }
  }
  // Wang's printed Phi'Phi(1,1) = 1.1541 and Phi'Rs(1) = 3.2147
  const matrix<double> HtH = pm.H.transpose() * pm.H;
  EXPECT_NEAR(HtH(0, 0), 1.1541, 5e-5);
  EXPECT_NEAR(pm.H.col(0).sum(), 3.2147, 5e-5);
}

// Wang's result for r_w = 10, x(k_i) = [0.1; 0.2], r = 1: dU = [0.1269 0.1034 0.0829 0.0650].
TEST(QP, UnconstrainedOptimumMatchesWangExample1_2) {
  const mpc_problem pb = wang_example_1_2(10.0);
  const auto s = build_qp<double>(pb);
  const vector<double> x = (vector<double>(2) << 0.1, 0.2).finished();
  const vector<double> r = vector<double>::Ones(1);
  const vector<double> u_prev = vector<double>::Zero(1);
  const auto qp = instantiate(s, x, r, u_prev);
  const auto res = hildreth_literal(qp, pb.solver);
  EXPECT_EQ(res.status, hildreth_status::unconstrained_optimal);
  const double want[] = {0.1269, 0.1034, 0.0829, 0.0650};
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(res.dU(i), want[i], 5e-5) << i;
}

// P x + H dU reproduces a direct simulation of the augmented model, for random data.
TEST(Prediction, ReproducesDirectSimulation) {
  std::mt19937_64 rng(test_seed("Prediction.ReproducesDirectSimulation"));
  std::normal_distribution<double> g(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const mpc_problem pb = random_problem(rng, 3, 2, 2, 12, 4);
    const auto a = augment<double>(pb.model);
    const auto pm = predict<double>(a, pb.prediction_horizon, pb.control_horizon);
    vector<double> x(a.A.rows());
    for (auto& v : x) v = g(rng);
    vector<double> dU(pm.H.cols());
    for (auto& v : dU) v = g(rng);
    const vector<double> Y = pm.P * x + pm.H * dU;
    vector<double> xs = x;
    const Eigen::Index p = a.B.cols();
    const Eigen::Index q = a.C.rows();
    for (int k = 0; k < pb.prediction_horizon; ++k) {
      const vector<double> du =
          k < pb.control_horizon ? vector<double>(dU.segment(k * p, p)) : vector<double>::Zero(p);
      xs = a.A * xs + a.B * du;
      const vector<double> y = a.C * xs;
      for (Eigen::Index j = 0; j < q; ++j)
        EXPECT_NEAR(Y(k * q + j), y(j), 1e-9 * (1.0 + std::fabs(y(j))));
    }
  }
}

// Rows for p = 1, N_c = 2 with every bound, in the seed's order, with their names.
TEST(Constraints, RowsInSeedOrderWithNames) {
  mpc_problem pb = wang_example_1_2(1.0);
  pb.control_horizon = 2;
  pb.limits.du_min = vector<double>::Constant(1, -0.1);
  pb.limits.du_max = vector<double>::Constant(1, 0.2);
  pb.limits.u_min = vector<double>::Constant(1, -1.0);
  pb.limits.u_max = vector<double>::Constant(1, 2.0);
  const auto s = build_qp<double>(pb);
  const matrix<double> M_want =
      (matrix<double>(8, 2) << -1, 0, 0, -1, 1, 0, 0, 1, -1, 0, -1, -1, 1, 0, 1, 1).finished();
  EXPECT_EQ(s.constraints.M, M_want);
  const vector<double> u_prev = vector<double>::Constant(1, 0.5);
  const vector<double> g = s.constraints.gamma(u_prev, vector<double>::Zero(2));
  const vector<double> g_want =
      (vector<double>(8) << 0.1, 0.1, 0.2, 0.2, 1.5, 1.5, 1.5, 1.5).finished();
  EXPECT_TRUE(g.isApprox(g_want)) << g.transpose();
  EXPECT_EQ(s.constraints.labels[0].name(), "du_min[move 1, input 1]");
  EXPECT_EQ(s.constraints.labels[3].name(), "du_max[move 2, input 1]");
  EXPECT_EQ(s.constraints.labels[5].name(), "u_min[move 2, input 1]");
  EXPECT_EQ(s.constraints.labels[7].name(), "u_max[move 2, input 1]");
}

TEST(Constraints, OutputRowsFollowInputRows) {
  mpc_problem pb = wang_example_1_2(1.0);
  pb.limits.u_max = vector<double>::Constant(1, 2.0);
  pb.limits.y_max = vector<double>::Constant(1, 0.9);
  const auto s = build_qp<double>(pb);
  ASSERT_EQ(s.constraints.count(), 4 + 10);
  EXPECT_EQ(s.constraints.labels[4].name(), "y_max[step 1, output 1]");
  // y_max rows: H dU <= y_max - P x
  EXPECT_EQ(s.constraints.M.row(4), s.prediction.H.row(0));
  EXPECT_EQ(s.constraints.Gx.row(13), -s.prediction.P.row(9));
}

// A QP built around a chosen solution: E, x*, active rows with lambda* > 0, inactive rows
// with slack. Hildreth run long enough must find x* and lambda*.
TEST(Hildreth, FindsManufacturedSolution) {
  std::mt19937_64 rng(test_seed("Hildreth.FindsManufacturedSolution"));
  for (int trial = 0; trial < 25; ++trial) {
    const manufactured_qp mq = manufacture_qp(rng, 6, 10, 3);
    const auto res = hildreth_literal(mq.qp, {200000, 1e-26});
    ASSERT_EQ(res.status, hildreth_status::converged) << "trial " << trial;
    EXPECT_LT((res.dU - mq.x).lpNorm<Eigen::Infinity>(), 1e-8) << "trial " << trial;
    EXPECT_LT((res.lambda - mq.lambda).lpNorm<Eigen::Infinity>(), 1e-7) << "trial " << trial;
  }
}

TEST(Hildreth, UnconstrainedShortcutWhenFeasible) {
  std::mt19937_64 rng(test_seed("Hildreth.UnconstrainedShortcutWhenFeasible"));
  manufactured_qp mq = manufacture_qp(rng, 4, 6, 0); // nothing active: x* is unconstrained
  const auto res = hildreth_literal(mq.qp, {});
  EXPECT_EQ(res.status, hildreth_status::unconstrained_optimal);
  EXPECT_EQ(res.sweeps, 0);
  EXPECT_LT((res.dU - mq.x).lpNorm<Eigen::Infinity>(), 1e-12);
}

TEST(Hildreth, ReportsBudgetExhausted) {
  std::mt19937_64 rng(test_seed("Hildreth.ReportsBudgetExhausted"));
  const manufactured_qp mq = manufacture_qp(rng, 6, 10, 3);
  const auto res = hildreth_literal(mq.qp, {1, 1e-30});
  EXPECT_EQ(res.status, hildreth_status::budget_exhausted);
  EXPECT_EQ(res.sweeps, 1);
  EXPECT_GT(res.last_dlambda2, 0.0);
}

// The literal Algorithm 1 and the offline/online split agree in double, sweep for sweep.
TEST(Hildreth, LiteralAndOnlineAgreeInDouble) {
  std::mt19937_64 rng(test_seed("Hildreth.LiteralAndOnlineAgreeInDouble"));
  std::normal_distribution<double> g(0.0, 1.0);
  int constrained = 0;
  for (int trial = 0; trial < 30; ++trial) {
    mpc_problem pb = random_problem(rng, 3, 2, 2, 10, 3);
    pb.solver.max_sweeps = 1 + trial * 7;
    const auto s_ref = build_qp<reference>(pb);
    const auto s = build_qp<double>(pb);
    const auto data = make_hildreth_data<double>(s_ref, pb.solver);
    hildreth_workspace<double> ws(data.dims);
    vector<double> x(s.model.A.rows());
    for (auto& v : x) v = g(rng) * 2.0;
    const vector<double> r = vector<double>::Constant(2, g(rng));
    const vector<double> u_prev = vector<double>::Zero(2);
    const auto lit = hildreth_literal(instantiate(s, x, r, u_prev), pb.solver);
    const auto st = hildreth_online(data, ws, x, r, u_prev, false);
    EXPECT_EQ(st.status, lit.status) << "trial " << trial;
    EXPECT_EQ(st.sweeps, lit.sweeps) << "trial " << trial;
    const vector<double>& dU = ws.dU;
    const vector<double>& lambda = ws.lambda;
    const double scale = 1.0 + lit.dU.lpNorm<Eigen::Infinity>();
    EXPECT_LT((dU - lit.dU).lpNorm<Eigen::Infinity>(), 1e-9 * scale) << "trial " << trial;
    EXPECT_LT((lambda - lit.lambda).lpNorm<Eigen::Infinity>(),
              1e-9 * (1.0 + lit.lambda.lpNorm<Eigen::Infinity>()))
        << "trial " << trial;
    if (lit.status != hildreth_status::unconstrained_optimal) ++constrained;
  }
  EXPECT_GT(constrained, 10); // the comparison exercised the sweeps, not only the shortcut
}

// Controllability: the augmented pair is controllable iff (Am, Bm) is and there is no zero at 1.
TEST(Controllability, HandCases) {
  const plant_model good{(matrix<double>(2, 2) << 1, 1, 0, 1).finished(),
                         (matrix<double>(2, 1) << 0.5, 1).finished(),
                         (matrix<double>(1, 2) << 1, 0).finished()};
  auto r = check_controllability(good);
  EXPECT_TRUE(r.augmented_controllable);
  EXPECT_TRUE(r.theorem_agrees());
  // (Am, Bm) uncontrollable: the second state is not reached
  const plant_model uncontrollable{(matrix<double>(2, 2) << 0.5, 0, 0, 0.7).finished(),
                                   (matrix<double>(2, 1) << 1, 0).finished(),
                                   (matrix<double>(1, 2) << 1, 1).finished()};
  r = check_controllability(uncontrollable);
  EXPECT_FALSE(r.plant_controllable);
  EXPECT_FALSE(r.augmented_controllable);
  EXPECT_TRUE(r.theorem_agrees());
  // a differentiator: y = xm(k) - xm(k-1) has a zero at z = 1
  const plant_model zero_at_one{(matrix<double>(2, 2) << 0, 0, 1, 0).finished(),
                                (matrix<double>(2, 1) << 1, 0).finished(),
                                (matrix<double>(1, 2) << 1, -1).finished()};
  r = check_controllability(zero_at_one);
  EXPECT_TRUE(r.plant_controllable);
  EXPECT_FALSE(r.no_zero_at_one);
  EXPECT_FALSE(r.augmented_controllable);
  EXPECT_TRUE(r.theorem_agrees());
  EXPECT_THROW(require_controllable(zero_at_one), setup_error);
}

TEST(Setup, ErrorsNameTheQuantity) {
  const auto quantity_of = [](mpc_problem pb) {
    try {
      validate(pb);
    } catch (const setup_error& e) {
      return e.quantity();
    }
    return std::string("accepted");
  };
  mpc_problem pb = wang_example_1_2(1.0);
  EXPECT_EQ(quantity_of(pb), "accepted");
  auto bad = pb;
  bad.control_horizon = 11;
  EXPECT_EQ(quantity_of(bad), "horizon.control");
  bad = pb;
  bad.input_rate_weight(0) = 0.0;
  EXPECT_EQ(quantity_of(bad), "weights.input_rate[0]");
  bad = pb;
  bad.limits.u_min = vector<double>::Constant(1, 1.0);
  bad.limits.u_max = vector<double>::Constant(1, -1.0);
  EXPECT_EQ(quantity_of(bad), "constraints.u_min[0]");
  bad = pb;
  bad.model.Bm = matrix<double>::Ones(2, 1);
  EXPECT_EQ(quantity_of(bad), "model.B");
  bad = pb;
  bad.prediction_horizon = 0;
  EXPECT_EQ(quantity_of(bad), "horizon.prediction");
}

TEST(Setup, MatrixOutsideTheFormatIsATypedError) {
  mpc_problem pb = wang_example_1_2(1.0);
  pb.limits.u_max = vector<double>::Constant(1, 1000.0); // g0 = 1000 does not fit Q3.12
  const auto s = build_qp<reference>(pb);
  try {
    (void)make_hildreth_data<fixed<3, 12>>(s, pb.solver);
    FAIL() << "accepted";
  } catch (const setup_error& e) {
    EXPECT_EQ(e.quantity(), "constraint bounds g0");
    EXPECT_NE(std::string(e.what()).find("does not fit q3.12"), std::string::npos) << e.what();
  }
}

// A Q format's ends are compared exactly: q31.32 ends at 2^31 - 2^-32, which is 2^31 as a
// double, so 2^31 itself (and anything between) is refused, the ends fit, and the message gives
// the exact end. In 32-bit storage the ends are doubles and are said as such. The typed format
// and its run-time twin agree.
template <class T>
void expect_exact_ends(const std::string& hi_text, const std::string& lo_text) {
  const int F = scalar_traits<T>::fraction_bits();
  const reference hi = to_reference(scalar_traits<T>::from_raw_clamped(INT64_MAX));
  const reference lsb = ldexp(reference(1), -F);
  const reference lo = -hi - lsb;
  const auto one = [](const reference& v) { return matrix<reference>::Constant(1, 1, v); };
  const std::string name = scalar_traits<T>::name();
  EXPECT_EQ(round_into<T>(one(hi), "m").at(0), scalar_traits<T>::from_raw_clamped(INT64_MAX))
      << name;
  EXPECT_EQ(to_reference(round_into<T>(one(lo), "m").at(0)), lo) << name;
  for (const reference& out :
       {reference(hi + lsb / 1024), reference(hi + lsb), reference(lo - lsb / 1024)}) {
    try {
      (void)round_into<T>(one(out), "m");
      ADD_FAILURE() << name << ": accepted " << out.str(0);
    } catch (const format_range_error& e) {
      EXPECT_NE(std::string(e.what()).find("does not fit " + name + " (range " + lo_text + " to " +
                                           hi_text + ")"),
                std::string::npos)
          << e.what();
    }
  }
}

TEST(Setup, AQFormatsEndsAreComparedExactly) {
  expect_exact_ends<fixed<31, 32>>("2147483647.99999999976716935634613037109375", "-2147483648");
  expect_exact_ends<fixed<15, 16>>("32767.99998474121", "-32768");
  for (const char* name : {"q31.32", "q15.16"}) {
    const qformat_context ctx(parse_scalar_name(name).format);
    const qformat_scope scope(ctx);
    if (std::string(name) == "q31.32")
      expect_exact_ends<qvalue>("2147483647.99999999976716935634613037109375", "-2147483648");
    else
      expect_exact_ends<qvalue>("32767.99998474121", "-32768");
  }
}

// The receding-horizon loop drives Wang's unconstrained Example 1.2 to its reference
// (integral action: zero offset) and applies exactly the first move of each dU.
TEST(Controller, ClosedLoopTracksWithoutOffset) {
  const mpc_problem pb = wang_example_1_2(1.0);
  closed_loop_setup setup;
  setup.xm0 = vector<double>::Zero(1);
  setup.xm_prev = vector<double>::Zero(1);
  setup.u_prev = vector<double>::Zero(1);
  setup.reference = vector<double>::Ones(1);
  setup.steps = 60;
  const auto run = simulate<double>(pb, setup);
  ASSERT_EQ(run.size(), 60U);
  EXPECT_NEAR(run.back().y(0), 1.0, 1e-6);
  for (const auto& s : run) EXPECT_EQ(s.du(0), s.dU(0));
}

// The plant in the reference type, the controller in Q15.16: still no offset beyond what the
// format resolves, and the plant's own state never passes through the controller's type.
TEST(Controller, FixedPointControllerOnAReferencePlant) {
  const mpc_problem pb = wang_example_1_2(1.0);
  closed_loop_setup setup;
  setup.xm0 = vector<double>::Zero(1);
  setup.xm_prev = vector<double>::Zero(1);
  setup.u_prev = vector<double>::Zero(1);
  setup.reference = vector<double>::Ones(1);
  setup.steps = 80;
  const auto run = simulate<counted_fixed<15, 16>, reference>(pb, setup);
  EXPECT_NEAR(run.back().y(0), 1.0, 1e-3);
  fixed_event_counts events;
  for (const auto& s : run) events += s.events;
  EXPECT_EQ(events.total(), 0U);
}

// Projection clips the applied move to the rate limit and reports how far it moved it.
TEST(Controller, ProjectionClipsAndReportsTheDistance) {
  mpc_problem pb = wang_example_1_2(0.01); // light weight: large unconstrained moves
  pb.limits.du_min = vector<double>::Constant(1, -0.05);
  pb.limits.du_max = vector<double>::Constant(1, 0.05);
  pb.solver.max_sweeps = 2; // far from converged: the computed move breaks the limit
  pb.options.project_applied_move = true;
  mpc_controller<double> ctrl(make_controller_data<double>(pb), vector<double>::Zero(1),
                              vector<double>::Zero(1));
  const auto st = ctrl.step(vector<double>::Zero(1), vector<double>::Ones(1));
  const double computed = ctrl.workspace().dU(0);
  EXPECT_GT(computed, 0.05);
  EXPECT_EQ(ctrl.applied_move()(0), 0.05);
  EXPECT_DOUBLE_EQ(st.projection_distance, computed - 0.05);
}

} // namespace
} // namespace qmpc::test
