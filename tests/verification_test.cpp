// The verification engine on known cases: the active-set reference (manufactured solutions,
// degeneracy, infeasibility), the instrumented scalar, and `check` on the shipped scenarios.

#include "qmpc_test_paths.hpp"
#include "support/problems.hpp"
#include "support/seed.hpp"

#include <qmpc/core/active_set.hpp>
#include <qmpc/core/controller.hpp>
#include <qmpc/core/scenario.hpp>
#include <qmpc/numerics/error_metrics.hpp>
#include <qmpc/reports/text.hpp>
#include <qmpc/verify/check.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>

#include <random>

namespace qmpc::test {
namespace {

using R = reference;

qp_instance<R> qp_in_reference(const qp_instance<double>& q) {
  return {matrix_cast<R>(q.E), matrix_cast<R>(q.F), matrix_cast<R>(q.M), matrix_cast<R>(q.gamma)};
}

TEST(ActiveSet, FindsManufacturedSolutionsAndCertifiesThem) {
  std::mt19937_64 rng(test_seed("ActiveSet.FindsManufacturedSolutions"));
  for (int trial = 0; trial < 30; ++trial) {
    const manufactured_qp mq = manufacture_qp(rng, 8, 20, trial % 6);
    const qp_instance<R> qp = qp_in_reference(mq.qp);
    const active_set_data<R> data(qp.E, qp.M);
    const auto res = solve_active_set(data, qp.F, qp.gamma, R(1e-30));
    ASSERT_EQ(res.status, active_set_status::optimal);
    // the manufactured data are doubles: agreement to their precision
    EXPECT_LT(static_cast<double>((res.x - matrix_cast<R>(mq.x)).cwiseAbs().maxCoeff()), 1e-12);
    EXPECT_LT(static_cast<double>((res.lambda - matrix_cast<R>(mq.lambda)).cwiseAbs().maxCoeff()),
              1e-11);
    const auto k = kkt(qp, res.x, res.lambda);
    EXPECT_LT(static_cast<double>(k.stationarity), 1e-40);
    EXPECT_LT(static_cast<double>(k.primal_violation), 1e-40);
    EXPECT_LT(static_cast<double>(k.complementarity), 1e-40);
    EXPECT_FALSE(res.degenerate());
  }
}

// The same row twice and a bound with min = max: several rows tight, lambda not unique.
TEST(ActiveSet, ReportsDegenerateProblems) {
  std::mt19937_64 rng(test_seed("ActiveSet.ReportsDegenerateProblems"));
  manufactured_qp mq = manufacture_qp(rng, 4, 6, 2);
  qp_instance<double> q = mq.qp;
  q.M.conservativeResize(7, Eigen::NoChange);
  q.gamma.conservativeResize(7);
  q.M.row(6) = q.M.row(0); // a duplicate of an active row
  q.gamma(6) = q.gamma(0);
  const qp_instance<R> qp = qp_in_reference(q);
  const auto res = solve_active_set(active_set_data<R>(qp.E, qp.M), qp.F, qp.gamma, R(1e-30));
  ASSERT_EQ(res.status, active_set_status::optimal);
  EXPECT_TRUE(res.degenerate());
  EXPECT_LT(static_cast<double>((res.x - matrix_cast<R>(mq.x)).cwiseAbs().maxCoeff()), 1e-12);
  const auto k = kkt(qp, res.x, res.lambda);
  EXPECT_LT(static_cast<double>(k.stationarity), 1e-40);

  // du_min = du_max: lower and upper rows both tight at the optimum
  mpc_problem pb = wang_example_1_2(1.0);
  pb.limits.du_min = vector<double>::Constant(1, 0.05);
  pb.limits.du_max = vector<double>::Constant(1, 0.05);
  const auto s = build_qp<R>(pb);
  const vector<R> x = (vector<R>(2) << R(0), R(0)).finished();
  const vector<R> r = vector<R>::Ones(1);
  const vector<R> u_prev = vector<R>::Zero(1);
  const auto inst = instantiate(s, x, r, u_prev);
  const auto r2 =
      solve_active_set(active_set_data<R>(inst.E, inst.M), inst.F, inst.gamma, R(1e-30));
  ASSERT_EQ(r2.status, active_set_status::optimal);
  EXPECT_TRUE(r2.degenerate());
  for (Eigen::Index i = 0; i < r2.x.size(); ++i)
    EXPECT_NEAR(static_cast<double>(r2.x(i)), 0.05, 1e-40);
}

TEST(ActiveSet, DetectsInfeasibleConstraints) {
  qp_instance<R> qp;
  qp.E = matrix<R>::Identity(1, 1) * 2;
  qp.F = vector<R>::Zero(1);
  qp.M = (matrix<R>(2, 1) << R(1), R(-1)).finished(); // x <= -1 and x >= 1
  qp.gamma = (vector<R>(2) << R(-1), R(-1)).finished();
  const auto res = solve_active_set(active_set_data<R>(qp.E, qp.M), qp.F, qp.gamma, R(1e-30));
  EXPECT_EQ(res.status, active_set_status::infeasible);
}

// An answer that is not finite has residuals that are not numbers, never 0 (min x^2 subject to
// x <= 1: E = 2, F = 0, M = 1, gamma = 1). By hand: dU = inf gives the gradient 2 inf = inf, the
// slack inf - 1 = inf, and lambda inf times it inf; dU = nan, lambda = 0 gives NaN everywhere
// the answer enters, and a dual violation of 0.
TEST(Kkt, AnAnswerThatIsNotFiniteIsNotCalledOptimal) {
  qp_instance<R> qp;
  qp.E = matrix<R>::Identity(1, 1) * 2;
  qp.F = vector<R>::Zero(1);
  qp.M = matrix<R>::Ones(1, 1);
  qp.gamma = vector<R>::Ones(1);
  const R inf = std::numeric_limits<R>::infinity();
  const R nan = std::numeric_limits<R>::quiet_NaN();
  const auto inf_answer =
      kkt(qp, vector<R>(vector<R>::Constant(1, inf)), vector<R>(vector<R>::Constant(1, inf)));
  EXPECT_EQ(inf_answer.stationarity, inf);
  EXPECT_EQ(inf_answer.primal_violation, inf);
  EXPECT_EQ(inf_answer.complementarity, inf);
  EXPECT_EQ(inf_answer.dual_violation, R(0));
  const auto nan_answer =
      kkt(qp, vector<R>(vector<R>::Constant(1, nan)), vector<R>(vector<R>::Zero(1)));
  EXPECT_TRUE(boost::multiprecision::isnan(nan_answer.stationarity));
  EXPECT_TRUE(boost::multiprecision::isnan(nan_answer.primal_violation));
  EXPECT_TRUE(boost::multiprecision::isnan(nan_answer.complementarity)); // 0 times NaN
  EXPECT_EQ(nan_answer.dual_violation, R(0));
}

// An answer that is not finite has no finite error: the worst over the steps keeps what is not a
// number instead of passing it over (std::max keeps its first argument against a NaN). With
// the reference at 1e5 the constrained double integrator's f16 step overflows at once (its
// largest value is 65504), so the applied input is infinite and everything computed from it
// (the objective, the output one sample later) is not finite either.
TEST(Check, AnAnswerThatIsNotFiniteHasNoFiniteWorstError) {
  EXPECT_TRUE(std::isnan(max_keeping_nan(0.0, std::nan(""))));
  EXPECT_TRUE(std::isnan(max_keeping_nan(std::nan(""), 1.0)));
  EXPECT_EQ(max_keeping_nan(2.0, 1.0), 2.0);
  EXPECT_TRUE(
      std::isnan(max_abs(vector<double>((vector<double>(3) << 1, std::nan(""), -3).finished()))));
  EXPECT_TRUE(boost::multiprecision::isnan(
      max_abs(vector<R>((vector<R>(2) << R(-4), std::numeric_limits<R>::quiet_NaN()).finished()))));
  EXPECT_EQ(max_abs(vector<double>((vector<double>(2) << 1, -3).finished())), 3.0);
  EXPECT_EQ(max_abs(vector<double>(0)), 0.0);
  const double nan = std::nan("");
  EXPECT_TRUE(is_worse(nan, 1.0));
  EXPECT_FALSE(is_worse(1.0, nan)) << "the first NaN stays the worst";
  EXPECT_FALSE(is_worse(nan, nan));
  EXPECT_TRUE(is_worse(2.0, 1.0));
  EXPECT_FALSE(is_worse(1.0, 1.0));
  EXPECT_FALSE(std::signbit(max_keeping_nan(0.0, -std::nan("")))) << "printed nan, not -nan";
  // bits of agreement: -log2 of the relative error, from 0 to 53, and 0 for one not finite
  EXPECT_EQ(bits_of_agreement(0.25, 1), 2.0);
  EXPECT_EQ(bits_of_agreement(0, 1), 53.0);
  EXPECT_EQ(bits_of_agreement(8, 1), 0.0);
  EXPECT_EQ(bits_of_agreement(std::numeric_limits<double>::infinity(), 1), 0.0);
  EXPECT_EQ(bits_of_agreement(std::nan(""), 1), 0.0);

  std::ifstream in(std::string(QMPC_SCENARIO_DIR) + "/double_integrator_constrained.json");
  nlohmann::json j = nlohmann::json::parse(in);
  j["reference"] = {1e5};
  const scenario sc = parse_scenario(j.dump(), "far.json");
  verify::check_settings settings;
  settings.scalars = {"f16"};
  settings.steps = 3;
  const verify::check_report rep = verify::run_check(sc, settings);
  ASSERT_EQ(rep.representations.size(), 1U);
  const verify::representation_check& f16 = rep.representations[0];
  EXPECT_FALSE(std::isfinite(f16.worst_move_error));
  EXPECT_FALSE(std::isfinite(f16.worst_distance_to_optimum));
  EXPECT_FALSE(std::isfinite(f16.worst_objective_gap)) << f16.worst_objective_gap;
  EXPECT_FALSE(std::isfinite(f16.loop_u.absolute));
  EXPECT_FALSE(std::isfinite(f16.loop_y.absolute)) << f16.loop_y.absolute;
  EXPECT_EQ(f16.loop_u.bits, 0.0);
  const std::string text = reports::to_text(rep);
  EXPECT_EQ(text.find("-nan"), std::string::npos) << text;
  // a move that is not a number is within no limit
  EXPECT_EQ(text.find("within the rate limits"), std::string::npos) << text;
  EXPECT_EQ(text.find("within the input limits"), std::string::npos) << text;
  EXPECT_NE(text.find("worst rate violation not a number (du_min[input 1], step 1: the applied "
                      "value is not finite); worst input violation not a number (u_min[input 1], "
                      "step 1"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("closed loop u nan (0.0 bits of the u range), y nan (0.0 bits)"),
            std::string::npos)
      << text;
}

// A limit broken many times over is said in three significant digits, as every other number of
// the check (it was printed in full with two decimals: "(123456.70x the limit)").
TEST(Check, ABrokenLimitIsSaidInThreeSignificantDigits) {
  verify::representation_check r;
  r.steps = 1;
  r.worst_du = {5.0, 123456.7, "du_max[input 1]", 3};
  r.worst_u = {0.25, 0.5, "u_min[input 2]", 4};
  const std::vector<verify::finding> found = verify::judge(r, 40, verify::verdict_thresholds{});
  std::string rate, input;
  for (const verify::finding& f : found) {
    if (f.id == verify::rule::rate_limit_broken) rate = f.message;
    if (f.id == verify::rule::input_limit_broken) input = f.message;
  }
  EXPECT_EQ(rate, "the applied move exceeds du_max[input 1] by 5 (1.23e+05x the limit) at step 3");
  EXPECT_EQ(input, "the applied input exceeds u_min[input 2] by 0.25 (0.5x the limit) at step 4");
}

// A QP that no move satisfies has no optimum to certify: the check counts those steps and says
// so instead of calling the active set's last point a certified optimum (the constrained double
// integrator with the output held in [2, 3], from y = 0, where the input and its rate limits
// cannot get it there in one sample).
TEST(Check, AnInfeasibleQpIsSaidToBeOne) {
  std::ifstream in(std::string(QMPC_SCENARIO_DIR) + "/double_integrator_constrained.json");
  nlohmann::json j = nlohmann::json::parse(in);
  j["constraints"]["y_min"] = 2;
  j["constraints"]["y_max"] = 3;
  const scenario sc = parse_scenario(j.dump(), "infeasible.json");
  verify::check_settings settings;
  settings.scalars = {"f64"};
  settings.steps = 3;
  const verify::check_report rep = verify::run_check(sc, settings);
  EXPECT_GT(rep.infeasible_steps, 0);
  EXPECT_LE(rep.infeasible_steps, rep.constrained_steps);
  const std::string text = reports::to_text(rep);
  EXPECT_NE(text.find("constrained steps infeasible: no move meets every limit"), std::string::npos)
      << text;
  EXPECT_EQ(text.find("certified by KKT"), std::string::npos) << text;
  // the built-in scenario has none, and its reference is certified
  const verify::check_report quad = verify::run_check(
      load_scenario(std::string(QMPC_SCENARIO_DIR) + "/quadcopter_rate.json"), settings);
  EXPECT_EQ(quad.infeasible_steps, 0);
  EXPECT_NE(reports::to_text(quad).find("certified by KKT residuals"), std::string::npos);
}

// The events line counts every kind of event, checked overflows too (q4.11:checked overflows on
// the built-in quadcopter's first 20 steps).
TEST(Check, TheEventsLineCountsCheckedOverflows) {
  verify::check_settings settings;
  settings.scalars = {"q4.11:checked"};
  settings.steps = 20;
  const verify::check_report rep = verify::run_check(
      load_scenario(std::string(QMPC_SCENARIO_DIR) + "/quadcopter_rate.json"), settings);
  const auto& e = rep.representations.at(0).events;
  ASSERT_GT(e.checked_overflows, 0U);
  const std::string text = reports::to_text(rep);
  EXPECT_NE(text.find("invalid, " + std::to_string(e.checked_overflows) + " checked overflows\n"),
            std::string::npos)
      << text;
}

// A limit the scenario leaves out is the format's own extreme, exactly and without an event: in a
// 64-bit Q format the highest value is not a double (q31.32: 2^31 - 2^-32 rounds to 2^31), and
// converting it counted a saturation that the check then gave to the first quantity of the loop.
// Nothing in these loops saturates: every quantity's events are zero, as are the steps'. And in a
// wrapping 64-bit format the highest value converted from double wrapped to the lowest.
TEST(Check, AnAbsentLimitCountsNoEvent) {
  using T = fixed<31, 32, round_nearest, saturate, counted_events>;
  const mpc_problem pb = wang_example_1_2(1.0); // no limits
  {
    const fixed_event_scope events;
    const controller_data<T> d = make_controller_data<T>(prepare_controller(pb));
    EXPECT_EQ(events.counts().total(), 0U);
    ASSERT_EQ(d.du_hi.size(), 1U);
    EXPECT_EQ(d.du_lo[0].raw(), T::lowest().raw());
    EXPECT_EQ(d.du_hi[0].raw(), T::highest().raw());
    EXPECT_EQ(d.u_lo[0].raw(), T::lowest().raw());
    EXPECT_EQ(d.u_hi[0].raw(), T::highest().raw());
    // wrapping, the highest value converted from double wrapped to the lowest: an absent upper
    // limit clipped every projected move to it
    using W = fixed<31, 32, round_nearest, wrap, counted_events>;
    const controller_data<W> w = make_controller_data<W>(prepare_controller(pb));
    EXPECT_EQ(w.du_hi[0].raw(), W::highest().raw());
    EXPECT_EQ(w.u_hi[0].raw(), W::highest().raw());
    EXPECT_EQ(events.counts().total(), 0U);
  }
  for (const char* file : {"/double_integrator.json", "/wang_example_1_2.json"}) {
    verify::check_settings settings;
    settings.scalars = {"q31.32", "q15.48", "q15.16", "q40.23:floor"};
    const verify::check_report rep =
        verify::run_check(load_scenario(std::string(QMPC_SCENARIO_DIR) + file), settings);
    for (const auto& r : rep.representations) {
      EXPECT_EQ(r.events.total(), 0U) << file << " " << r.scalar;
      ASSERT_FALSE(r.ranges.empty()) << file << " " << r.scalar;
      for (const auto& q : r.ranges)
        EXPECT_EQ(q.range.events.total(), 0U) << file << " " << r.scalar << " " << q.range.name;
    }
    // with the applied move projected onto limits that are absent, a wrapping 64-bit format's
    // closed loop is the one without the projection
    scenario projected = load_scenario(std::string(QMPC_SCENARIO_DIR) + file);
    settings.scalars = {"q31.32:wrap", "q15.48:wrap"};
    const verify::check_report plain = verify::run_check(projected, settings);
    projected.problem.options.project_applied_move = true;
    const verify::check_report clipped = verify::run_check(projected, settings);
    for (std::size_t i = 0; i < plain.representations.size(); ++i) {
      const auto& p = plain.representations[i];
      const auto& c = clipped.representations[i];
      EXPECT_EQ(c.loop_u.absolute, p.loop_u.absolute) << file << " " << p.scalar;
      EXPECT_EQ(c.result, p.result) << file << " " << p.scalar;
      EXPECT_LT(p.loop_u.absolute, 1e-6) << file << " " << p.scalar;
    }
  }
}

// The events a runner gives its quantities are its own loop's: another runner's loop on the same
// thread between this one's making and its start, or between two of its steps (q4.11 saturates
// on the quadcopter), is not counted. Here the inputs round into both formats without an event,
// so each runner's quantities' events add up to its steps' (none at all in q15.16).
TEST(Runner, TheQuantitiesEventsAreThoseOfItsOwnLoop) {
  const scenario sc = load_scenario(std::string(QMPC_SCENARIO_DIR) + "/quadcopter_rate.json");
  const controller_offline off = prepare_controller(sc.problem);
  const closed_loop_setup setup = closed_loop_from(sc, 20);
  const auto loop = [&](verify::controller_runner& run) {
    run.start(matrix_cast<R>(setup.xm_prev), matrix_cast<R>(setup.u_prev),
              matrix_cast<R>(setup.reference));
    fixed_event_counts steps;
    verify::step_record rec;
    run_plant_loop<R>(sc.problem, setup,
                      [&](int, const vector<R>& xm, const vector<R>&, const vector<R>&) {
                        run.step(xm, rec);
                        steps += rec.events;
                        return rec.u;
                      });
    fixed_event_counts quantities;
    for (const auto& q : run.ranges()) quantities += q.events;
    return std::pair{steps, quantities};
  };
  const auto q15 = verify::make_runner(parse_scalar_name("q15.16"), off);
  const auto q4 = verify::make_runner(parse_scalar_name("q4.11"), off);
  const auto [q4_steps, q4_quantities] = loop(*q4);
  ASSERT_GT(q4_steps.saturations, 0U);
  EXPECT_EQ(q4_quantities, q4_steps);
  const auto [q15_steps, q15_quantities] = loop(*q15);
  EXPECT_EQ(q15_steps.total(), 0U);
  EXPECT_EQ(q15_quantities, q15_steps);

  // taking turns step by step, as two representations side by side do (the plant follows q15.16)
  const auto a = verify::make_runner(parse_scalar_name("q15.16"), off);
  const auto b = verify::make_runner(parse_scalar_name("q4.11"), off);
  for (verify::controller_runner* run : {a.get(), b.get()})
    run->start(matrix_cast<R>(setup.xm_prev), matrix_cast<R>(setup.u_prev),
               matrix_cast<R>(setup.reference));
  fixed_event_counts a_steps, b_steps;
  verify::step_record ra, rb;
  run_plant_loop<R>(sc.problem, setup,
                    [&](int, const vector<R>& xm, const vector<R>&, const vector<R>&) {
                      a->step(xm, ra);
                      b->step(xm, rb);
                      a_steps += ra.events;
                      b_steps += rb.events;
                      return ra.u;
                    });
  ASSERT_GT(b_steps.saturations, 0U);
  fixed_event_counts a_quantities, b_quantities;
  for (const auto& q : a->ranges()) a_quantities += q.events;
  for (const auto& q : b->ranges()) b_quantities += q.events;
  EXPECT_EQ(a_quantities, a_steps);
  EXPECT_EQ(b_quantities, b_steps);
}

// A measured state beyond the format saturates where it is rounded into the type, as a target's
// conversion of its measurement would: the step counts it (so does the first step for the
// loop's starting values), as solve() counts the rounding of its inputs. q7.8 holds Wang's
// example (range -128 to 128); the states here are not.
TEST(Runner, TheRoundingOfAMeasuredStateIsTheSteps) {
  const controller_offline off = prepare_controller(wang_example_1_2(1.0));
  const auto run = verify::make_runner(parse_scalar_name("q7.8"), off);
  run->start(vector<R>::Constant(1, R(300)), vector<R>::Zero(1), vector<R>::Zero(1));
  verify::step_record first, second, third;
  run->step(vector<R>::Constant(1, R(200)), first);
  EXPECT_EQ(first.events.saturations, 2U) << "xm(-1) = 300 and xm(0) = 200";
  run->step(vector<R>::Constant(1, R(-500)), second);
  EXPECT_GE(second.events.saturations, 1U);
  const std::uint64_t measured = second.events.saturations;
  run->step(vector<R>::Constant(1, R(0.5)), third);
  fixed_event_counts quantities;
  for (const auto& q : run->ranges()) quantities += q.events;
  fixed_event_counts steps = first.events;
  steps += second.events;
  steps += third.events;
  EXPECT_EQ(quantities, steps);
  EXPECT_GT(measured, 0U);
}

// A runner computes bit for bit what the bare controller computes (the trace policy changes
// no value), and records the named quantities of the step: here the q15.16 twin against the
// typed fixed<15, 16> run without any trace.
TEST(Runner, SameResultsAsTheBareControllerAndRangesPerQuantity) {
  mpc_problem pb = wang_example_1_2(1.0);
  pb.limits.du_min = vector<double>::Constant(1, -0.05);
  pb.limits.du_max = vector<double>::Constant(1, 0.05);
  closed_loop_setup setup{vector<double>::Zero(1),
                          vector<double>::Zero(1),
                          vector<double>::Zero(1),
                          vector<double>::Ones(1),
                          30,
                          std::nullopt};
  using q = fixed<15, 16>;
  const auto plain = simulate<q, R>(pb, setup);
  const auto runner = verify::make_runner(parse_scalar_name("q15.16"), prepare_controller(pb));
  runner->start(matrix_cast<R>(setup.xm_prev), matrix_cast<R>(setup.u_prev),
                matrix_cast<R>(setup.reference));
  std::vector<verify::step_record> traced;
  run_plant_loop<R>(pb, setup, [&](int, const vector<R>& xm, const vector<R>&, const vector<R>&) {
    traced.emplace_back();
    runner->step(xm, traced.back());
    return traced.back().u;
  });
  ASSERT_EQ(plain.size(), traced.size());
  int constrained = 0;
  for (std::size_t k = 0; k < plain.size(); ++k) {
    EXPECT_EQ(plain[k].u, matrix_cast<double>(traced[k].u)) << k;
    EXPECT_EQ(plain[k].dU, matrix_cast<double>(traced[k].dU)) << k;
    EXPECT_EQ(plain[k].sweeps, traced[k].sweeps) << k;
    EXPECT_EQ(traced[k].dlambda2.size(), static_cast<std::size_t>(traced[k].sweeps)) << k;
    if (traced[k].sweeps > 0) ++constrained;
  }
  EXPECT_GT(constrained, 0);
  std::vector<std::string> names;
  for (const auto& r : runner->ranges()) names.push_back(r.name);
  for (const char* want : {"x", "x_unc", "gamma", "K", "w", "lambda", "dlambda2", "dU", "u"})
    EXPECT_NE(std::find(names.begin(), names.end(), want), names.end()) << want;
  for (const auto& r : runner->ranges()) {
    if (r.name == "u") {
      double lo = 1e300, hi = -1e300;
      for (const auto& s : plain) {
        lo = std::min(lo, s.u(0));
        hi = std::max(hi, s.u(0));
      }
      EXPECT_EQ(r.min, lo);
      EXPECT_EQ(r.max, hi);
      EXPECT_EQ(r.count, 30U);
    }
  }
}

const std::string dir = QMPC_SCENARIO_DIR;

// The answer the toolkit exists to give: on the quadcopter, 40 sweeps do not suffice in any
// representation, and check says so with the limit, the step and the sweeps really needed.
TEST(Check, QuadcopterBudgetIsReportedInEveryRepresentation) {
  const scenario sc = load_scenario(dir + "/quadcopter_rate.json");
  verify::check_settings settings;
  settings.scalars = {"f64", "f32", "q15.16", "q7.24"};
  const verify::check_report rep = verify::run_check(sc, settings);
  ASSERT_EQ(rep.representations.size(), 4U);
  EXPECT_GT(rep.sweeps_needed.max, 40.0);
  for (const auto& r : rep.representations) {
    EXPECT_GT(r.budget_hits, 0) << r.scalar;
    EXPECT_NE(r.result, verify::verdict::pass) << r.scalar;
    EXPECT_GT(r.worst_du.fraction, 1.0) << r.scalar; // more than the limit itself beyond it
    EXPECT_EQ(r.worst_du.row, "du_max[input 1]") << r.scalar;
    EXPECT_EQ(r.worst_du.step, 0) << r.scalar;
    EXPECT_EQ(r.steps, 150) << r.scalar;
  }
  // the arithmetic is not the problem in f64: it follows the reference to rounding level
  EXPECT_LT(rep.representations[0].loop_u.absolute, 1e-12);
  // q15.16 cannot represent the seed's tolerance
  const auto& q = rep.representations[2];
  EXPECT_NE(std::find_if(q.warnings.begin(), q.warnings.end(),
                         [](const std::string& w) { return w.find("rounds to 0") != w.npos; }),
            q.warnings.end());
}

// The single QP at the scenario's state: the check's numbers are those an independent run of
// the controller in double gives, judged again here on the exact QP.
TEST(Check, SingleQpNumbersAgreeWithAnIndependentEvaluation) {
  const scenario sc = load_scenario(dir + "/wang_example_1_2_constrained.json");
  verify::check_settings settings;
  settings.scalars = {"f64", "q15.16"};
  settings.steps = 0;
  const auto rep = verify::run_check(sc, settings);
  EXPECT_EQ(rep.steps, 0);
  ASSERT_EQ(rep.representations[0].per_step.size(), 1U);
  const nlohmann::json j = verify::to_json(rep);
  EXPECT_EQ(j.at("qmpc_check"), 1);
  const auto& r0 = j.at("representations")[0];
  EXPECT_EQ(r0.at("scalar"), "f64");

  const closed_loop_setup setup = closed_loop_from(sc, 1);
  const auto run = simulate<double, R>(sc.problem, setup);
  ASSERT_EQ(run.size(), 1U);
  const auto& st = r0.at("per_step")[0];
  EXPECT_EQ(st.at("sweeps").get<int>(), run[0].sweeps);
  EXPECT_EQ(st.at("status"), to_string(run[0].status));
  EXPECT_EQ(st.at("dlambda2_per_sweep").size(), static_cast<std::size_t>(run[0].sweeps));
  EXPECT_EQ(st.at("u").get<std::vector<double>>(),
            std::vector<double>(run[0].u.data(), run[0].u.data() + run[0].u.size()));
  const auto s = build_qp<R>(sc.problem);
  const vector<R> x = augmented_state<R>(sc.problem.model, matrix_cast<R>(setup.xm0),
                                         matrix_cast<R>(setup.xm_prev));
  const qp_instance<R> qp =
      instantiate(s, x, matrix_cast<R>(sc.reference), matrix_cast<R>(setup.u_prev));
  const kkt_residuals<R> k = kkt(qp, matrix_cast<R>(run[0].dU), matrix_cast<R>(run[0].lambda));
  const auto& wk = r0.at("worst_kkt");
  EXPECT_EQ(wk.at("stationarity").get<double>(), static_cast<double>(k.stationarity));
  EXPECT_EQ(wk.at("primal_violation").get<double>(), static_cast<double>(k.primal_violation));
  EXPECT_EQ(wk.at("complementarity").get<double>(), static_cast<double>(k.complementarity));
  const auto opt = solve_active_set(active_set_data<R>(qp.E, qp.M), qp.F, qp.gamma, R(1e-30));
  EXPECT_EQ(r0.at("worst_distance_to_optimum").get<double>(),
            static_cast<double>(max_abs_diff(matrix_cast<R>(run[0].dU), opt.x)));
  EXPECT_NE(reports::to_text(rep).find("q15.16: "), std::string::npos);
}

} // namespace
} // namespace qmpc::test
