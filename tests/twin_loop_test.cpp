// The run-time twin against the typed format over whole closed loops: the controller compiled
// for fixed<I, F, R, O, counted_events> and the one the tool runs for the same name through
// qvalue give the same record at every step (dU, lambda, u, du, sweeps, status, the change of
// lambda and the active set after every sweep, the events) and the same ranges, for every
// built-in format, on the built-in quadcopter scenario (150 steps), the constrained double
// integrator and a small unconstrained plant whose data fit a format without integer bits.

#include "qmpc_test_paths.hpp"
#include "support/type_list.hpp"
#include "support/typed_runner.hpp"

#include <qmpc/core/scenario.hpp>
#include <qmpc/numerics/builtin_formats.hpp>
#include <qmpc/numerics/fixed_events.hpp>
#include <qmpc/numerics/io.hpp>
#include <qmpc/numerics/qvalue.hpp>
#include <qmpc/verify/remedies.hpp>
#include <qmpc/verify/runner_impl.hpp>

#include <gtest/gtest.h>

#include <iostream>
#include <string>
#include <utility>

namespace qmpc::test {
namespace {

using R = reference;

template <class T>
class TwinLoop : public ::testing::Test {};
TYPED_TEST_SUITE(TwinLoop, counted_builtins, format_test_names);

/// The ranges both runners recorded: the same names, extremes, counts and events.
void same_ranges(const verify::controller_runner& a, const verify::controller_runner& b,
                 const std::string& what) {
  const auto ra = a.ranges();
  const auto rb = b.ranges();
  EXPECT_EQ(ra.size(), rb.size()) << what;
  for (std::size_t i = 0; i < ra.size() && i < rb.size(); ++i) {
    EXPECT_EQ(ra[i].name, rb[i].name) << what;
    EXPECT_EQ(ra[i].min, rb[i].min) << what << " " << ra[i].name;
    EXPECT_EQ(ra[i].max, rb[i].max) << what << " " << ra[i].name;
    EXPECT_EQ(ra[i].count, rb[i].count) << what << " " << ra[i].name;
    EXPECT_EQ(ra[i].events, rb[i].events) << what << " " << ra[i].name;
  }
}

/// A stable two-state plant without limits whose offline data all lie in (-1, 1): the one kind
/// of loop a format without integer bits (q0.15) can run. (No constrained loop can: 1 / T_ii and
/// T_ii cannot both be below 1, and a rate limit's row of M holds a 1.)
scenario fractional_plant() {
  return parse_scenario(R"({"qmpc_scenario": 1, "name": "fractional plant",
    "model": {"A": [[0.8, 0.1], [0, 0.6]], "B": [[0.25], [0.5]], "C": [[0.5, 0]]},
    "horizon": {"prediction": 8, "control": 2}, "weights": {"input_rate": 2},
    "state": {"xm": [0.2, -0.1], "xm_prev": [0, 0], "u_prev": [0]},
    "reference": [0.25], "simulation": {"steps": 40}})",
                        "fractional_plant.json");
}

TYPED_TEST(TwinLoop, ClosedLoopsAreBitIdentical) {
  using T = TypeParam;
  const scalar_spec spec = parse_scalar_name(T::format_name());
  int loops = 0;
  for (const char* file :
       {"quadcopter_rate.json", "double_integrator_constrained.json", "fractional_plant.json"}) {
    const scenario sc = std::string(file) == "fractional_plant.json"
                            ? fractional_plant()
                            : load_scenario(std::string(QMPC_SCENARIO_DIR) + "/" + file);
    const controller_offline off = prepare_controller(sc.problem);
    std::unique_ptr<verify::controller_runner> typed, twin;
    try {
      typed = make_typed_runner(spec, off);
    } catch (const format_range_error& e) {
      // the twin must refuse the same data with the same message
      try {
        (void)verify::make_runner(spec, off);
        ADD_FAILURE() << file << ": the twin accepts data the typed format refuses: " << e.what();
      } catch (const format_range_error& f) {
        EXPECT_EQ(std::string(e.what()), std::string(f.what()));
      }
      continue;
    }
    twin = verify::make_runner(spec, off);
    EXPECT_EQ(typed->info().name, twin->info().name);
    EXPECT_EQ(typed->info().tolerance_in_type, twin->info().tolerance_in_type);
    const std::string what = std::string(file) + " in " + T::format_name();
    EXPECT_EQ(same_loops(sc, *typed, *twin, what), sc.steps);
    same_ranges(*typed, *twin, what);
    ++loops;
  }
  EXPECT_GT(loops, 0) << "no loop holds its data in " << T::format_name();
}

// The trace policy changes no bit: the step with the verifier's recording trace (the runner) and
// the bare step (no_trace, what a target runs) give the same inputs at every step, with the
// seed's settings and with every remedy of `qmpc check --remedies` (two-sided rows,
// over-relaxation, the KKT stop test, the polish, the shifted warm start). In a Q format whose
// events are not counted and whose accumulator saturates, the bare step ends the sweeps once one
// changes no lambda_i (repeats_are_exact): with the seed's settings it computes fewer sweeps on
// this loop (the tolerance rounds to 0 in q15.16 and q7.8, so only the budget ends the others),
// where the runner's record says, and still gives the bits of the whole budget, which the traced
// step computes.
template <class T>
class TraceChangesNoBit : public ::testing::Test {};
using traced_types =
    ::testing::Types<double, float, fixed<15, 16>, fixed<7, 8>, fixed<15, 16, round_floor, wrap>>;
TYPED_TEST_SUITE(TraceChangesNoBit, traced_types);

static_assert(repeats_are_exact<fixed<15, 16>, no_trace>);
static_assert(!repeats_are_exact<fixed<15, 16>, verify::recording_trace<fixed<15, 16>>>);
static_assert(!repeats_are_exact<counted_fixed<15, 16>, no_trace>, "its events are counted");
static_assert(!repeats_are_exact<fixed<15, 16, round_nearest, wrap>, no_trace>, "it wraps");
static_assert(!repeats_are_exact<qvalue, no_trace>, "it counts its events");
static_assert(!repeats_are_exact<double, no_trace>);

/// The loop of `sc` with both steps; returns {sweeps, computed sweeps} of the bare step.
template <class T>
std::pair<long, long> compare_traced_and_bare(const scenario& sc, const std::string& what) {
  const closed_loop_setup setup = closed_loop_from(sc, sc.steps);
  const std::vector<closed_loop_sample> bare = simulate<T, R>(sc.problem, setup);
  verify::runner_impl<T> traced(prepare_controller(sc.problem),
                                parse_scalar_name(scalar_traits<T>::name()), {});
  traced.start(matrix_cast<R>(setup.xm_prev), matrix_cast<R>(setup.u_prev),
               matrix_cast<R>(setup.reference));
  std::size_t k = 0;
  long sweeps = 0, computed = 0;
  verify::step_record rec;
  run_plant_loop<R>(
      sc.problem, setup, [&](int, const vector<R>& xm, const vector<R>&, const vector<R>&) {
        traced.step(xm, rec);
        EXPECT_EQ(matrix_cast<double>(rec.u), bare[k].u) << what << " step " << k;
        EXPECT_EQ(matrix_cast<double>(rec.dU), bare[k].dU) << what << " step " << k;
        EXPECT_EQ(matrix_cast<double>(rec.lambda), bare[k].lambda) << what << " step " << k;
        EXPECT_EQ(rec.sweeps, bare[k].sweeps) << what << " step " << k;
        EXPECT_EQ(rec.status, bare[k].status) << what << " step " << k;
        EXPECT_EQ(rec.last_dlambda2, bare[k].last_dlambda2) << what << " step " << k;
        EXPECT_EQ(rec.computed_sweeps, bare[k].computed_sweeps) << what << " step " << k;
        EXPECT_LE(bare[k].computed_sweeps, bare[k].sweeps) << what << " step " << k;
        sweeps += bare[k].sweeps;
        computed += bare[k].computed_sweeps;
        ++k;
        return rec.u;
      });
  EXPECT_EQ(k, bare.size()) << what;
  EXPECT_FALSE(traced.ranges().empty()) << what;
  return {sweeps, computed};
}

TYPED_TEST(TraceChangesNoBit, OverTheQuadcopterLoop) {
  using T = TypeParam;
  const scenario sc = load_scenario(std::string(QMPC_SCENARIO_DIR) + "/quadcopter_rate.json");
  const auto [sweeps, computed] = compare_traced_and_bare<T>(sc, "seed");
  if constexpr (repeats_are_exact<T, no_trace>) {
    EXPECT_LT(computed, sweeps) << "no sweep was left out";
  } else {
    EXPECT_EQ(computed, sweeps) << "floating point and a wrapping accumulator compute every sweep";
  }
  std::cout << scalar_traits<T>::name() << ": " << computed << " of " << sweeps
            << " sweeps computed\n";
  for (const verify::remedy& r : verify::default_remedies(sc)) {
    const auto [rs, rc] = compare_traced_and_bare<T>(verify::with_remedy(sc, r), r.name);
    if constexpr (!repeats_are_exact<T, no_trace>) {
      EXPECT_EQ(rc, rs) << r.name;
    }
    std::cout << "  " << r.name << ": " << rc << " of " << rs << " sweeps computed\n";
  }
}

} // namespace
} // namespace qmpc::test
