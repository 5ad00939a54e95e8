// The incremental dual update (g = T lambda kept up to date, dual_update::incremental) against
// the full one (every w from scratch, as (2.5.58) is written):
//  - fixed point: the same record at every step of whole closed loops (dU, lambda, u, du,
//    sweeps, status, the change of lambda and the active set after every sweep, the events), for
//    every built-in format and for Q formats that only the run-time twin runs, cold and warm;
//    also when the overflow guard sends the step back to the full update half-way;
//  - floating point: every w the sweeps compute lies within the stated bound of the exact
//    T(i,:) lambda - T_ii lambda_i + K_i (evaluated in the reference on the same lambda), over
//    whole closed loops in f64 and f32, cold and warm;
//  - the guard is the largest lambda for which no row's sum can leave the accumulator,
//    checked against an exact big-integer computation.

#include "qmpc_test_paths.hpp"
#include "support/type_list.hpp"
#include "support/typed_runner.hpp"

#include <qmpc/core/scenario.hpp>
#include <qmpc/numerics/builtin_formats.hpp>
#include <qmpc/numerics/io.hpp>

#include <boost/multiprecision/cpp_int.hpp>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace qmpc::test {
namespace {

using R = reference;

const char* const loop_scenarios[] = {"quadcopter_rate.json", "double_integrator_constrained.json"};

scenario load(const char* file) {
  return load_scenario(std::string(QMPC_SCENARIO_DIR) + "/" + file);
}

controller_offline offline(const scenario& sc, dual_update u, bool warm) {
  controller_offline off = prepare_controller(sc.problem);
  off.settings.update = u;
  off.options.warm_start = warm;
  return off;
}

template <class T>
class DualUpdateFixed : public ::testing::Test {};
TYPED_TEST_SUITE(DualUpdateFixed, counted_builtins, format_test_names);

TYPED_TEST(DualUpdateFixed, ClosedLoopsAreBitIdenticalToTheFullUpdate) {
  using T = TypeParam;
  const scalar_spec spec = parse_scalar_name(T::format_name());
  for (const char* file : loop_scenarios) {
    const scenario sc = load(file);
    for (const bool warm : {false, true}) {
      std::unique_ptr<verify::controller_runner> inc, full;
      try {
        inc = make_typed_runner(spec, offline(sc, dual_update::incremental, warm));
      } catch (const format_range_error&) {
        continue; // the data do not fit this format (the twin tests check the refusal)
      }
      full = make_typed_runner(spec, offline(sc, dual_update::full, warm));
      const std::string what =
          std::string(file) + " in " + T::format_name() + (warm ? " (warm)" : " (cold)");
      EXPECT_EQ(same_loops(sc, *inc, *full, what), sc.steps) << what;
    }
  }
}

// Formats no type is compiled for: the run-time twin's accumulator follows the same rule.
TEST(DualUpdateRunTime, ClosedLoopsAreBitIdenticalToTheFullUpdate) {
  for (const char* name : {"q1.14", "q12.19", "q4.11:floor:wrap", "q20.43", "q9.22:even"}) {
    const scalar_spec spec = parse_scalar_name(name);
    for (const char* file : loop_scenarios) {
      const scenario sc = load(file);
      std::unique_ptr<verify::controller_runner> inc, full;
      try {
        inc = verify::make_runner(spec, offline(sc, dual_update::incremental, false));
      } catch (const format_range_error&) {
        continue;
      }
      full = verify::make_runner(spec, offline(sc, dual_update::full, false));
      const std::string what = std::string(file) + " in " + name;
      EXPECT_EQ(same_loops(sc, *inc, *full, what), sc.steps) << what;
    }
  }
}

// The remedies change how the sweeps use g = T lambda: two-sided rows take both rows' own terms
// out of two sums a pair, over-relaxation updates from the relaxed candidate, the KKT stop test
// reads every row's sum after a sweep, the polish follows the sweeps, and the shifted warm start
// sums g from a moved lambda. With each, the incremental update computes the full one's bits over
// the quadcopter's closed loop, in typed formats and in one only the run-time twin runs.
TEST(DualUpdateRemedies, ClosedLoopsAreBitIdenticalToTheFullUpdate) {
  struct remedy {
    const char* name;
    void (*set)(controller_offline&);
    bool (*in_force)(const verify::controller_image&);
  };
  const remedy remedies[] = {
      {"two-sided rows", [](controller_offline& o) { o.settings.two_sided = true; },
       [](const verify::controller_image& i) { return !i.partner.empty(); }},
      {"relaxation 1.5", [](controller_offline& o) { o.settings.relaxation = 1.5; },
       [](const verify::controller_image& i) { return i.relaxed; }},
      {"kkt stop 1e-3",
       [](controller_offline& o) {
         o.settings.stop = stop_rule::kkt;
         o.settings.kkt_tolerance = 1e-3;
       },
       [](const verify::controller_image& i) { return i.stop == stop_rule::kkt; }},
      {"polish 5 rounds, 1e-2",
       [](controller_offline& o) {
         o.settings.polish_rounds = 5;
         o.settings.kkt_tolerance = 1e-2;
       },
       [](const verify::controller_image& i) { return i.polish_rounds == 5; }},
      {"shifted warm start",
       [](controller_offline& o) {
         o.options.warm_start = true;
         o.options.shift_warm_start = true;
       },
       [](const verify::controller_image& i) { return i.warm_start && !i.shift_from.empty(); }},
  };
  const scenario sc = load("quadcopter_rate.json");
  for (const remedy& rem : remedies) {
    for (const char* name : {"q15.16", "q7.24:floor", "q12.19"}) {
      const scalar_spec spec = parse_scalar_name(name);
      controller_offline inc_off = offline(sc, dual_update::incremental, false);
      controller_offline full_off = offline(sc, dual_update::full, false);
      rem.set(inc_off);
      rem.set(full_off);
      // q12.19 is not built in: the run-time twin (bit-identical to the typed format elsewhere)
      const bool typed = std::string(name) != "q12.19";
      const auto make = [&](const controller_offline& off) {
        return typed ? make_typed_runner(spec, off) : verify::make_runner(spec, off);
      };
      const std::unique_ptr<verify::controller_runner> inc = make(inc_off), full = make(full_off);
      const std::string what = std::string(rem.name) + " in " + name;
      ASSERT_TRUE(rem.in_force(inc->image())) << what << ": the step does not have the setting";
      ASSERT_EQ(inc->image().update, dual_update::incremental) << what;
      ASSERT_EQ(full->image().update, dual_update::full) << what;
      EXPECT_EQ(same_loops(sc, *inc, *full, what), sc.steps) << what;
    }
  }
}

/// The closed loop of a controller with the given data, every step's record in raw bits.
template <class T>
std::vector<std::vector<std::int64_t>> raw_loop(const scenario& sc, controller_data<T> data) {
  const closed_loop_setup setup = closed_loop_from(sc, sc.steps);
  mpc_controller<T> ctrl(std::move(data), matrix_cast<T>(setup.xm_prev),
                         matrix_cast<T>(setup.u_prev));
  const vector<T> r = matrix_cast<T>(setup.reference);
  std::vector<std::vector<std::int64_t>> out;
  run_plant_loop<double>(
      sc.problem, setup,
      [&](int, const vector<double>& xm, const vector<double>&, const vector<double>&) {
        const fixed_event_scope events;
        const controller_outcome<T> o = ctrl.step(matrix_cast<T>(xm), r);
        std::vector<std::int64_t> rec{o.sweeps, static_cast<int>(o.status),
                                      static_cast<std::int64_t>(events.counts().total())};
        for (const auto* v : {&ctrl.workspace().dU, &ctrl.workspace().lambda})
          for (Eigen::Index i = 0; i < v->size(); ++i) rec.push_back((*v)(i).raw());
        out.push_back(std::move(rec));
        return matrix_cast<double>(ctrl.applied_input()).eval();
      });
  return out;
}

// The step a target runs computes only dU's first p entries, the moves it applies
// (hildreth_view::dU_entries = p): what it applies, its multipliers, sweeps, status and events
// are those of the step that computes all nu, over whole closed loops, and so are the entries it
// computes.
template <class T>
void expect_applied_moves_alone_change_nothing(const char* file) {
  const scenario sc = load(file);
  const controller_offline off = prepare_controller(sc.problem);
  controller_data<T> all;
  try {
    all = make_controller_data<T>(off);
  } catch (const format_range_error&) {
    return; // the data do not fit this format
  }
  controller_data<T> applied = all;
  const int p = all.solver.dims.p;
  applied.solver.dU_entries = p;
  const closed_loop_setup setup = closed_loop_from(sc, sc.steps);
  mpc_controller<T> a(std::move(all), matrix_cast<T>(setup.xm_prev), matrix_cast<T>(setup.u_prev));
  mpc_controller<T> b(std::move(applied), matrix_cast<T>(setup.xm_prev),
                      matrix_cast<T>(setup.u_prev));
  const vector<T> r = matrix_cast<T>(setup.reference);
  const std::string what = std::string(file) + " in " + std::string(scalar_traits<T>::name());
  int constrained = 0;
  run_plant_loop<double>(
      sc.problem, setup,
      [&](int k, const vector<double>& xm, const vector<double>&, const vector<double>&) {
        fixed_event_scope ea;
        const controller_outcome<T> oa = a.step(matrix_cast<T>(xm), r);
        const fixed_event_counts events_a = ea.counts();
        fixed_event_scope eb;
        const controller_outcome<T> ob = b.step(matrix_cast<T>(xm), r);
        EXPECT_EQ(eb.counts(), events_a) << what << " step " << k;
        EXPECT_EQ(ob.sweeps, oa.sweeps) << what << " step " << k;
        EXPECT_EQ(ob.status, oa.status) << what << " step " << k;
        EXPECT_EQ(ob.polished, oa.polished) << what << " step " << k;
        const auto exact = [](const vector<T>& v) { return matrix_cast<R>(v).eval(); };
        EXPECT_EQ(exact(b.applied_input()), exact(a.applied_input())) << what << " step " << k;
        EXPECT_EQ(exact(b.applied_move()), exact(a.applied_move())) << what << " step " << k;
        EXPECT_EQ(exact(b.workspace().lambda), exact(a.workspace().lambda)) << what << " " << k;
        EXPECT_EQ(exact(b.workspace().dU.head(p)), exact(a.workspace().dU.head(p))) << what;
        if (oa.sweeps > 0) ++constrained;
        return matrix_cast<double>(a.applied_input()).eval();
      });
  EXPECT_GT(constrained, 0) << what << ": the loop must be constrained for it to matter";
}

/// Two-sided rows as two rows of the dual, the way a sweep over both rows of each pair computes
/// them: every w from its own whole row of T (its own and its partner's terms left out), both
/// multipliers of a pair minimising the dual together, rows in order, from lambda (cold: zero),
/// to the stop test of the data (||dlambda||^2, or every row's KKT residual). An independent
/// statement of what the pairs' one variable nu_t = lambda_i - lambda_o must compute.
template <class T>
std::vector<T> two_row_sweeps(const hildreth_data<T>& d, const vector<T>& K, std::vector<T> lambda,
                              hildreth_status& status) {
  using tr = scalar_traits<T>;
  const int m = d.dims.m;
  const auto at = [](int i) { return static_cast<std::size_t>(i); };
  const auto sum_without = [&](int a, int first, int second) {
    typename tr::accumulator acc = tr::zero_accumulator();
    for (int j = 0; j < m; ++j)
      if (j != first && j != second) tr::mac(acc, d.Tdual[at(a * m + j)], lambda[at(j)]);
    return tr::round(acc) + K(a);
  };
  status = hildreth_status::budget_exhausted;
  for (int sweep = 0; sweep < d.max_sweeps; ++sweep) {
    dot_accumulator<T> norm2;
    const auto set = [&](int i, const T& next) {
      const T change = next - lambda[at(i)];
      norm2.add_product(change, change);
      lambda[at(i)] = next;
    };
    for (int i = 0; i < m; ++i) {
      const int o = d.partner[at(i)];
      if (o >= 0 && o < i) continue; // with row o
      const T wi = sum_without(i, i, o);
      if (o < 0) {
        const T candidate = -(wi * d.inv_diag[at(i)]);
        set(i, T(0) < candidate ? candidate : T(0));
        continue;
      }
      const T wo = sum_without(o, o, i);
      T next_i = T(0), next_o = T(0);
      if (wi < T(0))
        next_i = -(wi * d.inv_diag[at(i)]);
      else if (wo < T(0))
        next_o = -(wo * d.inv_diag[at(o)]);
      set(i, next_i);
      set(o, next_o);
    }
    bool stop = norm2.result() < d.tolerance;
    if (d.stop == stop_rule::kkt) {
      stop = true;
      for (int i = 0; i < m; ++i) {
        const T slack = sum_without(i, -1, -1); // T(i,:) lambda + K_i
        const T residual = slack < T(0) ? -slack : (T(0) < lambda[at(i)] ? slack : T(0));
        stop = stop && residual < d.kkt_tolerance;
      }
    }
    if (stop) {
      status = hildreth_status::converged;
      break;
    }
  }
  return lambda;
}

/// A setting of the two-sided rows' closed loop (TwoSidedPairs).
struct pairs_case {
  const char* file;
  bool one_sided_inputs; ///< no u_min: the input rows stay unpaired
  bool warm;
  bool kkt_stop;
};

// Two-sided rows sweep the pairs, one variable each (hildreth_view::pair_rows, pair_T): over the
// closed loops of both constrained scenarios they compute what the two rows of each pair would,
// in Q formats exactly (their sums are exact and their offline data's opposite rows exact
// negatives), in double to rounding (the sums are taken in another order); cold and warm, with
// either stop test, and with rows left unpaired.
template <class T>
void expect_pairs_compute_both_rows(const pairs_case& pc) {
  scenario sc = load(pc.file);
  sc.problem.solver.two_sided = true;
  if (pc.one_sided_inputs) sc.problem.limits.u_min.reset();
  if (pc.kkt_stop) {
    sc.problem.solver.stop = stop_rule::kkt;
    sc.problem.solver.kkt_tolerance = 1e-4;
  }
  controller_offline off = prepare_controller(sc.problem);
  off.options.warm_start = pc.warm;
  controller_data<T> data;
  try {
    data = make_controller_data<T>(off);
  } catch (const format_range_error&) {
    return; // the data do not fit this format
  }
  const std::size_t m = static_cast<std::size_t>(data.solver.dims.m);
  const std::size_t unpaired = static_cast<std::size_t>(
      std::count(data.solver.partner.begin(), data.solver.partner.end(), -1));
  ASSERT_EQ(data.solver.pair_rows.size(), (m + unpaired) / 2) << pc.file;
  EXPECT_EQ(unpaired > 0, pc.one_sided_inputs) << pc.file;
  const closed_loop_setup setup = closed_loop_from(sc, sc.steps);
  mpc_controller<T> ctrl(data, matrix_cast<T>(setup.xm_prev), matrix_cast<T>(setup.u_prev));
  const vector<T> r = matrix_cast<T>(setup.reference);
  const std::string what = std::string(pc.file) + " in " + std::string(scalar_traits<T>::name()) +
                           (pc.one_sided_inputs ? ", no u_min" : "") + (pc.warm ? ", warm" : "") +
                           (pc.kkt_stop ? ", KKT stop" : "");
  int constrained = 0;
  double worst = 0;
  run_plant_loop<double>(
      sc.problem, setup,
      [&](int k, const vector<double>& xm, const vector<double>&, const vector<double>&) {
        std::vector<T> start(m, T(0));
        if (pc.warm)
          for (std::size_t i = 0; i < m; ++i)
            start[i] = ctrl.workspace().lambda(static_cast<Eigen::Index>(i));
        const controller_outcome<T> o = ctrl.step(matrix_cast<T>(xm), r);
        if (o.status != hildreth_status::unconstrained_optimal) {
          ++constrained;
          hildreth_status status{};
          const std::vector<T> lambda =
              two_row_sweeps(data.solver, ctrl.workspace().K, start, status);
          EXPECT_EQ(o.status, status) << what << " step " << k;
          double scale = 1, diff = 0;
          for (Eigen::Index i = 0; i < ctrl.workspace().lambda.size(); ++i) {
            const T a = ctrl.workspace().lambda(i), b = lambda[static_cast<std::size_t>(i)];
            if constexpr (scalar_traits<T>::kind == scalar_kind::fixed_point) {
              EXPECT_EQ(a.raw(), b.raw()) << what << " step " << k << " row " << i;
            }
            scale = std::max(scale, std::fabs(scalar_traits<T>::to_double(b)));
            diff = std::max(diff, std::fabs(scalar_traits<T>::to_double(a - b)));
          }
          worst = std::max(worst, diff / scale);
        }
        return matrix_cast<double>(ctrl.applied_input()).eval();
      });
  EXPECT_GT(constrained, 0) << what;
  EXPECT_LE(worst, 1e-9) << what;
  std::printf("%s: %d constrained steps, largest multiplier difference / size %.3g\n", what.c_str(),
              constrained, worst);
}

TEST(TwoSidedPairs, ComputeWhatBothRowsOfEachPairWould) {
  std::vector<pairs_case> cases;
  for (const char* file : loop_scenarios)
    for (const bool one_sided : {false, true})
      for (const auto& [warm, kkt] : {std::pair{false, false}, {true, false}, {false, true}})
        cases.push_back({file, one_sided, warm, kkt});
  for (const pairs_case& pc : cases) {
    expect_pairs_compute_both_rows<fixed<15, 16, round_nearest, saturate, counted_events>>(pc);
    expect_pairs_compute_both_rows<fixed<7, 8, round_nearest, saturate, counted_events>>(pc);
    expect_pairs_compute_both_rows<double>(pc);
  }
}

TEST(AppliedMovesAlone, ClosedLoopsApplyTheSameBits) {
  for (const char* file : loop_scenarios) {
    expect_applied_moves_alone_change_nothing<
        fixed<15, 16, round_nearest, saturate, counted_events>>(file);
    expect_applied_moves_alone_change_nothing<fixed<7, 24, round_floor, saturate, counted_events>>(
        file);
    expect_applied_moves_alone_change_nothing<fixed<7, 8, round_nearest, saturate, counted_events>>(
        file);
    expect_applied_moves_alone_change_nothing<float>(file);
    expect_applied_moves_alone_change_nothing<double>(file);
  }
}

// Where nothing overflows, a saturating format and the same format wrapping compute the same
// bits. The saturating one sets lambda_i = 0 where w_i >= 0 without forming -(w_i / T_ii)
// (products_keep_sign); the wrapping one forms it every time. The same records over whole
// closed loops show the shortcut exact; each loop must report no event for the comparison to
// hold, and must be constrained for it to matter.
template <int I, int F, class Rounding>
void expect_shortcut_is_the_multiply(const char* file) {
  using S = fixed<I, F, Rounding, saturate, counted_events>;
  using W = fixed<I, F, Rounding, wrap, counted_events>;
  ASSERT_TRUE(products_keep_sign<S>());
  ASSERT_FALSE(products_keep_sign<W>());
  const scenario sc = load(file);
  const controller_offline off = prepare_controller(sc.problem);
  controller_data<S> ds;
  controller_data<W> dw;
  try {
    ds = make_controller_data<S>(off);
    dw = make_controller_data<W>(off);
  } catch (const format_range_error&) {
    return; // the data do not fit this format
  }
  const auto skipping = raw_loop<S>(sc, ds);
  const auto multiplying = raw_loop<W>(sc, dw);
  std::int64_t sweeps = 0, events = 0;
  for (const auto& rec : multiplying) {
    sweeps += rec[0];
    events += rec[2];
  }
  const std::string what = std::string(file) + " in " + S::format_name();
  ASSERT_EQ(events, 0) << what << ": an event makes the two formats differ";
  EXPECT_GT(sweeps, 0) << what;
  EXPECT_EQ(skipping, multiplying) << what;
}

TEST(ZeroWhereWNonnegative, ClosedLoopsAreThoseOfTheMultiply) {
  for (const char* file : loop_scenarios) {
    expect_shortcut_is_the_multiply<15, 16, round_nearest>(file);
    expect_shortcut_is_the_multiply<7, 24, round_floor>(file);
    expect_shortcut_is_the_multiply<31, 32, round_nearest_even>(file);
  }
}

// With the guard lowered below the multipliers the loop reaches, the step leaves the incremental
// update half-way through a sweep and must still compute the full update's bits.
TEST(DualUpdateGuard, FallingBackHalfWayChangesNoBit) {
  using T = fixed<15, 16, round_nearest, saturate, counted_events>;
  const scenario sc = load("quadcopter_rate.json");
  const controller_offline off = prepare_controller(sc.problem);
  controller_data<T> full = make_controller_data<T>(off);
  full.solver.update = dual_update::full;
  const auto reference_loop = raw_loop<T>(sc, full);
  int sweeps_total = 0;
  for (const auto& rec : reference_loop) sweeps_total += static_cast<int>(rec[0]);
  ASSERT_GT(sweeps_total, 0) << "the loop must be constrained for the guard to matter";
  for (const std::int64_t guard_raw : {0, 1, 100, 5000, 70000}) {
    controller_data<T> guarded = make_controller_data<T>(off);
    ASSERT_EQ(guarded.solver.update, dual_update::incremental);
    guarded.solver.lambda_guard = T::from_raw(static_cast<std::int32_t>(guard_raw));
    EXPECT_EQ(raw_loop<T>(sc, guarded), reference_loop) << "guard raw " << guard_raw;
  }
}

// The guard against an exact computation: with L the guard's raw value and S_i the row sums of
// |raw| (T(i,:) and -T_ii), every S_i L fits the accumulator, and S_i (L + 1) does not for the
// widest row unless L is the format's largest value.
template <class T>
void check_guard(const scenario& sc) {
  using big = boost::multiprecision::cpp_int;
  controller_data<T> d;
  try {
    d = make_controller_data<T>(prepare_controller(sc.problem));
  } catch (const format_range_error&) {
    return; // the data do not fit this format
  }
  const int m = d.solver.dims.m;
  big widest = 0;
  for (int i = 0; i < m; ++i) {
    big row = abs(big(d.solver.neg_diag[static_cast<std::size_t>(i)].raw()));
    for (int j = 0; j < m; ++j)
      row += abs(big(d.solver.Tdual[static_cast<std::size_t>(i * m + j)].raw()));
    widest = std::max(widest, row);
  }
  const big acc_max = (big(1) << (scalar_traits<T>::accumulator_bits() - 1)) - 1;
  const big L = d.solver.lambda_guard.raw();
  EXPECT_LE(widest * L, acc_max) << T::format_name() << ": " << sc.file;
  if (d.solver.lambda_guard.raw() != T::highest().raw()) {
    EXPECT_GT(widest * (L + 1), acc_max) << T::format_name() << ": " << sc.file;
  }
}

TEST(DualUpdateGuard, IsTheLargestSafeMultiplier) {
  for (const char* file : loop_scenarios) {
    const scenario sc = load(file);
    check_guard<fixed<15, 16>>(sc);
    check_guard<fixed<7, 8>>(sc);
    check_guard<fixed<3, 12>>(sc);
    check_guard<fixed<23, 8>>(sc);
    check_guard<fixed<31, 32>>(sc);
  }
  // a format where the guard binds: large T entries in a narrow accumulator cannot be built
  // from a scenario, so the rule is checked on a synthetic row too
  using T = fixed<15, 16>;
  const std::vector<T> Tdual{T::highest(), T::highest(), T::highest(), T::highest()};
  const std::vector<T> neg_diag{T::lowest() + T::from_raw(1), T::lowest() + T::from_raw(1)};
  const T guard = dual_lambda_guard<T>(Tdual, neg_diag, 2);
  using big = boost::multiprecision::cpp_int;
  const big row = 3 * big(T::highest().raw());
  const big acc_max = (big(1) << 63) - 1;
  EXPECT_EQ(big(guard.raw()), acc_max / row);
}

/// Checks, as the step reports them, that every w of the sweeps lies within the bound of the
/// exact value on the same multipliers (floating point, dual_update::incremental):
///   g_k is updated as g_k <- fl(g_k + fl(T_ki fl(lambda_i' - lambda_i))); with u the unit
///   roundoff and u' = u / (1 - u), its error e_k = g_k - (T lambda)_k grows per update by at
///   most (2u + u^2) |T_ki d| + u' (|g_k'| + |e_k'|), d the exact change, so
///   |e_k'| <= (|e_k| + (2u + u^2) |T_ki d| + u' |g_k'|) / (1 - u');
///   w = fl(fl(g_i + fl(-T_ii lambda_i)) + K_i) then lies within
///   |e_i| + u |T_ii lambda_i| + u' (|w| + |w| / (1 - u) + |K_i|) of the exact value.
template <class T>
class float_bound_trace {
public:
  float_bound_trace(const hildreth_data<T>& d, const std::vector<R>& lambda0)
      : m_(d.dims.m), T_(to_r(d.Tdual)), nd_(to_r(d.neg_diag)), lambda_(lambda0),
        g_(static_cast<std::size_t>(m_), R(0)), e_(g_) {
    const R u = ldexp(R(1), -scalar_traits<T>::precision_bits);
    u_ = u;
    up_ = u / (1 - u);
    // a warm start: g = T lambda summed in order over the nonzero lambda, each term an update
    for (int j = 0; j < m_; ++j)
      if (lambda_[static_cast<std::size_t>(j)] != 0)
        update(j, lambda_[static_cast<std::size_t>(j)]);
  }
  void value(quantity q, const T& v) {
    const R x = from_t(v);
    if (q == quantity::K) K_.push_back(x);
    if (q == quantity::w) {
      const auto i = static_cast<std::size_t>(row_);
      const R exact = g_[i] + nd_[i] * lambda_[i] + K_[i];
      const R bound =
          e_[i] + u_ * abs(nd_[i] * lambda_[i]) + up_ * (abs(x) + abs(x) / (1 - u_) + abs(K_[i]));
      const R err = abs(x - exact);
      ++checked_;
      if (err > bound * (1 + ldexp(R(1), -100)) && ++failures_ <= 5)
        ADD_FAILURE() << scalar_traits<T>::name() << ": w of row " << i << " is " << err.str(6)
                      << " from the exact value, beyond the bound " << bound.str(6);
      worst_ = std::max(worst_, bound > 0 ? err / bound : R(0));
    }
    if (q == quantity::lambda) {
      const auto i = static_cast<std::size_t>(row_);
      const R change = x - lambda_[i];
      lambda_[i] = x;
      if (change != 0) update(row_, change);
      row_ = (row_ + 1) % m_;
    }
  }
  void sweep_done(int, const T* lambda, int m, const T&) {
    for (int i = 0; i < m; ++i)
      EXPECT_EQ(from_t(lambda[i]), lambda_[static_cast<std::size_t>(i)]); // the replay is right
  }
  [[nodiscard]] long checked() const { return checked_; }
  [[nodiscard]] double worst_ratio() const { return scalar_traits<R>::to_double(worst_); }

private:
  static R from_t(const T& v) { return R(scalar_traits<T>::to_double(v)); }
  static std::vector<R> to_r(const std::vector<T>& v) {
    std::vector<R> out;
    for (const T& x : v) out.push_back(from_t(x));
    return out;
  }
  /// lambda_i changed by `change`: every g_k gets T_ki change, with its rounding bound.
  void update(int i, const R& change) {
    const auto n = lambda_.size();
    for (std::size_t k = 0; k < n; ++k) {
      const R term = T_[k * n + static_cast<std::size_t>(i)] * change;
      g_[k] += term; // exact: the reference holds these sums of float products exactly enough
      e_[k] = (e_[k] + (2 * u_ + u_ * u_) * abs(term) + up_ * abs(g_[k])) / (1 - up_);
    }
  }

  int m_;
  std::vector<R> T_, nd_, lambda_, g_, e_, K_;
  R u_, up_;
  int row_ = 0;
  long checked_ = 0;
  int failures_ = 0;
  R worst_ = 0;
};

template <class T>
void check_float_bound(const char* file, bool warm) {
  const scenario sc = load(file);
  controller_offline off = prepare_controller(sc.problem);
  off.options.warm_start = warm;
  const controller_data<T> data = make_controller_data<T>(off);
  ASSERT_EQ(data.solver.update, dual_update::incremental);
  const closed_loop_setup setup = closed_loop_from(sc, sc.steps);
  mpc_controller<T> ctrl(data, matrix_cast<T>(setup.xm_prev), matrix_cast<T>(setup.u_prev));
  const vector<T> r = matrix_cast<T>(setup.reference);
  long checked = 0;
  double worst = 0;
  run_plant_loop<double>(
      sc.problem, setup,
      [&](int, const vector<double>& xm, const vector<double>&, const vector<double>&) {
        std::vector<R> lambda0;
        for (Eigen::Index i = 0; i < ctrl.workspace().lambda.size(); ++i)
          lambda0.push_back(warm ? R(scalar_traits<T>::to_double(ctrl.workspace().lambda(i)))
                                 : R(0));
        float_bound_trace<T> trace(data.solver, lambda0);
        ctrl.step(matrix_cast<T>(xm), r, trace);
        checked += trace.checked();
        worst = std::max(worst, trace.worst_ratio());
        return matrix_cast<double>(ctrl.applied_input()).eval();
      });
  EXPECT_GT(checked, 0) << file << ": no sweep ran";
  std::printf("%s %s %s: %ld w checked, largest error / bound %.3g\n", scalar_traits<T>::name(),
              file, warm ? "warm" : "cold", checked, worst);
}

TEST(DualUpdateFloat, EveryWLiesWithinTheStatedBound) {
  for (const char* file : loop_scenarios) {
    for (const bool warm : {false, true}) {
      check_float_bound<double>(file, warm);
      check_float_bound<float>(file, warm);
    }
  }
}

} // namespace
} // namespace qmpc::test
