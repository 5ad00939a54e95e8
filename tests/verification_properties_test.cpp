// Properties of the verification engine and the solver it judges (RapidCheck, inside
// googletest). ctest runs them with a fixed seed and a bounded case count (RC_PARAMS); every
// run prints its seed, every failure its shrunk counterexample. Problems come from
// support/generators.hpp and are valid by construction.

#include "support/generators.hpp"

#include <qmpc/core/active_set.hpp>
#include <qmpc/core/hildreth.hpp>
#include <qmpc/core/kkt.hpp>
#include <qmpc/core/model.hpp>
#include <qmpc/numerics/fixed_events.hpp>
#include <qmpc/verify/check.hpp>

#include <gtest/gtest.h>
#include <rapidcheck.h>
#include <rapidcheck/gtest.h>

#include <cmath>

namespace qmpc::test {
namespace {

using R = reference;

struct exact_case {
  qp_structure<R> s;
  qp_instance<R> qp;
  active_set_data<R> data;
  active_set_result<R> opt;
};

exact_case solve_exactly(const problem_case& c) {
  exact_case e{build_qp<R>(c.pb), {}, {}, {}};
  e.qp = instantiate(e.s, matrix_cast<R>(c.x), matrix_cast<R>(c.r), matrix_cast<R>(c.u_prev));
  e.data = active_set_data<R>(e.qp.E, e.qp.M);
  e.opt = solve_active_set(e.data, e.qp.F, e.qp.gamma, R(1e-30));
  return e;
}

double d(const R& x) { return scalar_traits<R>::to_double(x); }

// 1. The reference solution satisfies KKT to near its precision (50 digits; the residuals are
// scaled by the size of the data).
RC_GTEST_PROP(VerificationProperties, ReferenceSolutionSatisfiesKKT, ()) {
  const problem_case c = *gen_problem_case();
  const exact_case e = solve_exactly(c);
  RC_ASSERT(e.opt.status == active_set_status::optimal);
  const kkt_residuals<R> k = kkt(e.qp, e.opt.x, e.opt.lambda);
  const R scale = R(1) + e.qp.F.cwiseAbs().maxCoeff() + e.qp.gamma.cwiseAbs().maxCoeff() +
                  e.opt.lambda.cwiseAbs().maxCoeff();
  RC_ASSERT(d(k.stationarity / scale) < 1e-35);
  RC_ASSERT(d(k.primal_violation / scale) < 1e-35);
  RC_ASSERT(d(k.dual_violation / scale) < 1e-35);
  RC_ASSERT(d(k.complementarity / (scale * scale)) < 1e-35);
}

// 2. Converged in double implies a distance to the optimum within the bound its tolerance
// implies. Derivation (exact arithmetic): after the last sweep every row i satisfies its
// coordinate condition with the multipliers then current; the multipliers of rows j > i have
// since moved by dlambda_j, so (x, lambda) is an exact KKT point of the same QP with gamma
// moved by delta, |delta|_inf <= ||T||_inf ||dlambda||_2 < ||T||_inf sqrt(tol). Comparing the
// two KKT systems gives ||x - x*||_E^2 <= (||lambda||_1 + ||lambda*||_1) |delta|_inf, hence
//   ||x - x*||_inf <= sqrt((||lambda||_1 + ||lambda*||_1) ||T||_inf sqrt(tol) / lambda_min(E)).
// Double rounding adds a relative 1e-9 allowance on top.
RC_GTEST_PROP(VerificationProperties, ConvergedMeansWithinTheToleranceBound, ()) {
  problem_case c = *gen_problem_case();
  c.pb.solver.max_sweeps = 5000;
  const exact_case e = solve_exactly(c);
  const auto s = build_qp<double>(c.pb);
  const auto res = hildreth_literal(instantiate(s, c.x, c.r, c.u_prev), c.pb.solver);
  RC_CLASSIFY(res.status == hildreth_status::converged, "converged");
  if (res.status != hildreth_status::converged) return; // the property speaks of converged runs
  const matrix<R> T = e.data.T;
  R t_inf = 0;
  for (Eigen::Index i = 0; i < T.rows(); ++i) t_inf = std::max(t_inf, R(T.row(i).cwiseAbs().sum()));
  const double lmin = smallest_eigenvalue(matrix_cast<double>(e.qp.E));
  const double l1 = res.lambda.lpNorm<1>() + d(R(e.opt.lambda.cwiseAbs().sum()));
  const double bound = std::sqrt(l1 * d(t_inf) * std::sqrt(c.pb.solver.tolerance) / lmin);
  const double dist = d(R((matrix_cast<R>(res.dU) - e.opt.x).cwiseAbs().maxCoeff()));
  RC_ASSERT(dist <= bound * (1 + 1e-9) + 1e-9);
}

// 3. When the budget runs out, the check reports the residuals and the distance that an
// independent evaluation finds, and does not call the result a pass (no silent success).
RC_GTEST_PROP(VerificationProperties, BudgetExhaustedIsReportedAsItIs, ()) {
  problem_case c = *gen_problem_case();
  c.pb.solver.max_sweeps = *rc::gen::inRange(1, 4);
  const auto s = build_qp<double>(c.pb);
  const auto res = hildreth_literal(instantiate(s, c.x, c.r, c.u_prev), c.pb.solver);
  RC_CLASSIFY(res.status == hildreth_status::budget_exhausted, "budget exhausted");
  if (res.status != hildreth_status::budget_exhausted) return;
  const scenario sc = make_scenario(c.pb, c.x, c.u_prev, c.r);
  verify::check_settings settings;
  settings.scalars = {"f64"};
  settings.steps = 0;
  settings.sweep_cap = 10;
  const verify::check_report rep = verify::run_check(sc, settings);
  RC_ASSERT(rep.representations.size() == 1U);
  const auto& rc = rep.representations[0];
  RC_ASSERT(rc.budget_hits == 1);
  RC_ASSERT(rc.result != verify::verdict::pass);
  const exact_case e = solve_exactly(c);
  const kkt_residuals<R> k = kkt(e.qp, matrix_cast<R>(res.dU), matrix_cast<R>(res.lambda));
  const auto close = [](double a, double b) {
    return std::fabs(a - b) <= 1e-9 * (1 + std::fabs(b));
  };
  RC_ASSERT(close(rc.worst_kkt.primal_violation, d(k.primal_violation)));
  RC_ASSERT(close(rc.worst_kkt.complementarity, d(k.complementarity)));
  const double dist = d(R((matrix_cast<R>(res.dU) - e.opt.x).cwiseAbs().maxCoeff()));
  RC_ASSERT(close(rc.worst_distance_to_optimum, dist));
}

// 4. P and H reproduce a direct simulation of the augmented model.
RC_GTEST_PROP(VerificationProperties, PredictionMatchesSimulation, ()) {
  const problem_case c = *gen_problem_case();
  const auto a = augment<R>(c.pb.model);
  const auto pm = predict<R>(a, c.pb.prediction_horizon, c.pb.control_horizon);
  vector<R> dU(pm.H.cols());
  for (Eigen::Index i = 0; i < dU.size(); ++i) dU(i) = R(*rc::gen::inRange(-20, 21)) / 10;
  const vector<R> Y = pm.P * matrix_cast<R>(c.x) + pm.H * dU;
  vector<R> xs = matrix_cast<R>(c.x);
  const Eigen::Index p = a.B.cols();
  const Eigen::Index q = a.C.rows();
  for (int k = 0; k < c.pb.prediction_horizon; ++k) {
    const vector<R> du =
        k < c.pb.control_horizon ? vector<R>(dU.segment(k * p, p)) : vector<R>(vector<R>::Zero(p));
    xs = (a.A * xs + a.B * du).eval();
    const vector<R> y = a.C * xs;
    for (Eigen::Index j = 0; j < q; ++j)
      RC_ASSERT(d(R(abs(Y(k * q + j) - y(j)))) <= 1e-40 * (1 + d(R(abs(y(j))))));
  }
}

// 5. The literal Algorithm 1 and the offline/online form agree in double. A different sweep
// count is allowed only where the stop test sits on its threshold (a tie that rounding of
// either form may break), which the property then shows.
RC_GTEST_PROP(VerificationProperties, LiteralAndOnlineAgree, ()) {
  problem_case c = *gen_problem_case();
  c.pb.solver.max_sweeps = *rc::gen::inRange(1, 200);
  const auto s = build_qp<double>(c.pb);
  const auto lit = hildreth_literal(instantiate(s, c.x, c.r, c.u_prev), c.pb.solver);
  const auto data = make_hildreth_data<double>(build_qp<R>(c.pb), c.pb.solver);
  hildreth_workspace<double> ws(data.dims);
  const auto st = hildreth_online(data, ws, c.x, c.r, c.u_prev, false);
  RC_CLASSIFY(lit.status != hildreth_status::unconstrained_optimal, "constrained");
  if (st.sweeps != lit.sweeps || st.status != lit.status) {
    const double t = c.pb.solver.tolerance;
    RC_ASSERT(std::fabs(lit.last_dlambda2 - t) < 1e-6 * t ||
              std::fabs(st.last_dlambda2 - t) < 1e-6 * t);
    return;
  }
  const double scale = 1 + lit.dU.lpNorm<Eigen::Infinity>() + lit.lambda.lpNorm<Eigen::Infinity>();
  RC_ASSERT((ws.dU - lit.dU).lpNorm<Eigen::Infinity>() <= 1e-8 * scale);
}

// 6. float and Q formats stay within a derived bound of double, for the class of problems
// whose unconstrained optimum is feasible (limits at least twice its moves: built so below).
// There dU = Kx x + Kr r in one pass of multiply-accumulates. With u the unit roundoff of
// rounding to nearest (half an LSB, absolute, in fixed point; 2^-24 relative in float) and
// S = sum |K_ij| |v_j| over the terms:
//   fixed point: |dU_T - dU| <= LSB/2 (sum |K_ij| + sum |v_j| + 1) + N LSB^2 / 4 (coefficients
//                and inputs each rounded once, exact products, one final rounding);
//   float:       |dU_T - dU| <= (2u + u^2 + gamma_N) S, gamma_N = N u / (1 - N u);
// plus the double result's own gamma_N(2^-53) S. Constrained steps have no a-priori bound here:
// the range certificates of the proofs module are the place for that.
template <scalar T>
void within_derived_bound(const problem_case& base) {
  problem_case c = base;
  const auto s0 = build_qp<double>(c.pb);
  const auto unc =
      hildreth_literal(qp_instance<double>{s0.E, s0.Fx * c.x + s0.Fr * c.r,
                                           matrix<double>(0, s0.E.rows()), vector<double>(0)},
                       c.pb.solver);
  const Eigen::Index p = c.pb.model.inputs();
  vector<double> u_path = c.u_prev;
  double max_du = 0;
  double max_u = 0;
  for (int k = 0; k < c.pb.control_horizon; ++k) {
    u_path += unc.dU.segment(k * p, p);
    max_du = std::max(max_du, unc.dU.segment(k * p, p).lpNorm<Eigen::Infinity>());
    max_u = std::max(max_u, u_path.lpNorm<Eigen::Infinity>());
  }
  c.pb.limits.du_min = vector<double>::Constant(p, -2 * max_du - 1);
  c.pb.limits.du_max = vector<double>::Constant(p, 2 * max_du + 1);
  c.pb.limits.u_min = vector<double>::Constant(p, -2 * max_u - 1);
  c.pb.limits.u_max = vector<double>::Constant(p, 2 * max_u + 1);
  const hildreth_matrices h = make_hildreth_matrices(build_qp<R>(c.pb));
  const auto d64 = make_hildreth_data<double>(h, c.pb.solver);
  hildreth_workspace<double> w64(d64.dims);
  RC_ASSERT(hildreth_online(d64, w64, c.x, c.r, c.u_prev, false).status ==
            hildreth_status::unconstrained_optimal);
  hildreth_data<T> dt;
  try {
    dt = make_hildreth_data<T>(h, c.pb.solver);
  } catch (const format_range_error&) {
    RC_TAG("data does not fit the format: refused");
    return; // the format cannot hold this problem's data: refused, which is right
  }
  hildreth_workspace<T> wt(dt.dims);
  const fixed_event_scope events;
  const auto st = hildreth_online(dt, wt, matrix_cast<T>(c.x), matrix_cast<T>(c.r),
                                  matrix_cast<T>(c.u_prev), false);
  // outside the class: a saturating computation (counted, so never silent) has no such bound
  RC_CLASSIFY(events.counts().total() > 0, "saturated: outside the class");
  if (events.counts().total() > 0) return;
  const double res = scalar_traits<T>::resolution();
  const auto N = static_cast<double>(c.x.size() + c.r.size());
  const matrix<double> Kx = matrix_cast<double>(h.Kx);
  const matrix<double> Kr = matrix_cast<double>(h.Kr);
  for (Eigen::Index i = 0; i < w64.dU.size(); ++i) {
    const double coeffs = Kx.row(i).cwiseAbs().sum() + Kr.row(i).cwiseAbs().sum();
    const double inputs = c.x.cwiseAbs().sum() + c.r.cwiseAbs().sum();
    const double S = (Kx.row(i).cwiseAbs().transpose().cwiseProduct(c.x.cwiseAbs())).sum() +
                     (Kr.row(i).cwiseAbs().transpose().cwiseProduct(c.r.cwiseAbs())).sum();
    const double g64 = N * 0x1p-53 / (1 - N * 0x1p-53);
    double bound = 0;
    if constexpr (scalar_traits<T>::kind == scalar_kind::fixed_point) {
      bound = res / 2 * (coeffs + inputs + 1) + N * res * res / 4;
    } else {
      const double u = res / 2;
      bound = (2 * u + u * u + N * u / (1 - N * u) * (1 + u) * (1 + u)) * S;
    }
    bound += (g64 + 2 * 0x1p-53) * S; // the double result's own rounding
    const double err = std::fabs(scalar_traits<T>::to_double(wt.dU(i)) - w64.dU(i));
    RC_ASSERT(st.status == hildreth_status::unconstrained_optimal);
    RC_ASSERT(err <= bound);
  }
}
RC_GTEST_PROP(VerificationProperties, FloatWithinDerivedBound, ()) {
  within_derived_bound<float>(*gen_problem_case());
}
RC_GTEST_PROP(VerificationProperties, Q15_16WithinDerivedBound, ()) {
  within_derived_bound<counted_fixed<15, 16>>(*gen_problem_case());
}
RC_GTEST_PROP(VerificationProperties, Q7_24WithinDerivedBound, ()) {
  within_derived_bound<counted_fixed<7, 24>>(*gen_problem_case());
}

// 7. The controllability check agrees with Wang's theorem, on systems built to be
// controllable, to have an uncontrollable mode, or to have a transmission zero at 1.
RC_GTEST_PROP(VerificationProperties, ControllabilityAgreesWithTheTheorem, ()) {
  const int kind = *rc::gen::inRange(0, 3);
  const int n = *rc::gen::inRange(2, 6);
  plant_model m = gen_plant(n, 1, 1, false);
  if (kind == 1) { // an extra decoupled stable mode that the input cannot reach
    plant_model big{matrix<double>::Zero(n + 1, n + 1), matrix<double>::Zero(n + 1, 1),
                    matrix<double>::Zero(1, n + 1)};
    big.Am.topLeftCorner(n, n) = m.Am;
    big.Am(n, n) = 0.5;
    big.Bm.topRows(n) = m.Bm;
    big.Cm.leftCols(n) = m.Cm;
    big.Cm(0, n) = 1.0;
    m = big;
  } else if (kind == 2) { // Cm (I - Am)^-1 Bm = 0: a zero at z = 1
    const vector<double> g = (matrix<double>::Identity(n, n) - m.Am).partialPivLu().solve(m.Bm);
    vector<double> c = m.Cm.row(0).transpose();
    c -= g * (c.dot(g) / g.squaredNorm());
    m.Cm.row(0) = c.transpose();
  }
  const controllability_report r = check_controllability(m);
  RC_ASSERT(r.theorem_agrees());
  RC_ASSERT(r.augmented_controllable == (kind == 0));
  RC_ASSERT(r.plant_controllable == (kind != 1));
  RC_ASSERT(r.no_zero_at_one == (kind != 2));
}

// 8. The unconstrained shortcut is taken exactly when the unconstrained optimum is feasible.
RC_GTEST_PROP(VerificationProperties, ShortcutExactlyWhenFeasible, ()) {
  const problem_case c = *gen_problem_case();
  const exact_case e = solve_exactly(c);
  const vector<R> x_unc = -(e.data.Einv * e.qp.F);
  const bool feasible = ((e.qp.M * x_unc - e.qp.gamma).array() <= 0).all();
  const auto data = make_hildreth_data<R>(e.s, c.pb.solver);
  hildreth_workspace<R> ws(data.dims);
  const auto st = hildreth_online(data, ws, matrix_cast<R>(c.x), matrix_cast<R>(c.r),
                                  matrix_cast<R>(c.u_prev), false);
  RC_CLASSIFY(feasible, "unconstrained optimum feasible");
  RC_ASSERT((st.status == hildreth_status::unconstrained_optimal) == feasible);
  if (feasible) RC_ASSERT(d(R((ws.dU - e.opt.x).cwiseAbs().maxCoeff())) < 1e-40);
}

// The search: problems where 40 sweeps do not converge. The property "40 sweeps converge" is
// expected to be false; the test asserts that RapidCheck finds a counterexample, which it
// prints in shrunk form.
TEST(VerificationSearch, FindsProblemsWhere40SweepsDoNotConverge) {
  const bool holds = rc::check("40 Hildreth sweeps converge", [] {
    const problem_case c = *gen_problem_case();
    const auto s = build_qp<double>(c.pb);
    const auto res = hildreth_literal(instantiate(s, c.x, c.r, c.u_prev), c.pb.solver);
    RC_LOG() << c << "\nstatus " << to_string(res.status) << " after " << res.sweeps
             << " sweeps, last ||dlambda||^2 = " << res.last_dlambda2 << "\n";
    RC_ASSERT(res.status != hildreth_status::budget_exhausted);
  });
  EXPECT_FALSE(holds) << "no counterexample found: the search is too weak";
}

} // namespace
} // namespace qmpc::test
