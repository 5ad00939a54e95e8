// Genericity is tested, not assumed: the controller compiles and runs on the archetype scalar
// (the smallest type the `scalar` concept admits), and computes bit for bit what it computes in
// double, over a closed loop that binds its limits.

#include "qmpc_test_paths.hpp"
#include "support/archetype.hpp"
#include "support/problems.hpp"

#include <qmpc/core/controller.hpp>
#include <qmpc/core/scenario.hpp>
#include <qmpc/verify/work.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

namespace qmpc::test {
namespace {

static_assert(scalar<archetype>);
static_assert(!scalar<int>, "int has no scalar_traits");
static_assert(!scalar<long double>, "long double has no scalar_traits");

template <class T>
struct loop_run {
  std::vector<double> u;
  std::vector<int> sweeps;
};

/// The controller in T on a plant in double, through the portable step itself.
template <class T>
loop_run<T> run(const mpc_problem& pb, int steps) {
  const controller_data<T> data = make_controller_data<T>(pb);
  const step_dims& d = data.solver.dims;
  const auto n = static_cast<std::size_t>(d.n);
  const auto p = static_cast<std::size_t>(d.p);
  std::vector<T> x_unc(static_cast<std::size_t>(d.nu)), K(static_cast<std::size_t>(d.m)),
      lambda(K.size()), dU(x_unc.size()), x(static_cast<std::size_t>(d.nx())), xm_prev(n, T(0)),
      u_prev(p, T(0)), u(p), du(p), xm(n), r(static_cast<std::size_t>(d.q));
  std::vector<typename scalar_traits<T>::accumulator> g(K.size());
  for (auto& v : lambda) v = T(0);
  for (auto& v : r) v = scalar_traits<T>::from_double(1.0);
  const controller_buffers<T> b{
      {x_unc.data(), K.data(), lambda.data(), g.data(), dU.data(), nullptr, nullptr, nullptr},
      x.data(),
      xm_prev.data(),
      u_prev.data(),
      u.data(),
      du.data()};
  vector<double> plant = vector<double>::Zero(d.n);
  loop_run<T> out;
  for (int k = 0; k < steps; ++k) {
    for (std::size_t i = 0; i < n; ++i)
      xm[i] = scalar_traits<T>::from_double(plant(static_cast<Eigen::Index>(i)));
    const controller_outcome<T> o = controller_step(data.view(), b, xm.data(), r.data());
    out.sweeps.push_back(o.sweeps);
    vector<double> u_d(d.p);
    for (std::size_t j = 0; j < p; ++j) {
      u_d(static_cast<Eigen::Index>(j)) = scalar_traits<T>::to_double(u[j]);
      out.u.push_back(u_d(static_cast<Eigen::Index>(j)));
    }
    plant = pb.model.Am * plant + pb.model.Bm * u_d;
  }
  return out;
}

TEST(Archetype, RunsTheControllerBitForBitAsDouble) {
  mpc_problem pb = wang_example_1_2(1.0);
  pb.limits.du_min = vector<double>::Constant(1, -0.05);
  pb.limits.du_max = vector<double>::Constant(1, 0.05);
  pb.limits.u_min = vector<double>::Constant(1, -0.4);
  pb.limits.u_max = vector<double>::Constant(1, 0.4);
  const loop_run<archetype> a = run<archetype>(pb, 40);
  const loop_run<double> d = run<double>(pb, 40);
  EXPECT_EQ(a.u, d.u);
  EXPECT_EQ(a.sweeps, d.sweeps);
  int constrained = 0;
  for (const int s : d.sweeps) constrained += s > 0 ? 1 : 0;
  EXPECT_GT(constrained, 5) << "the loop must bind its limits to exercise the sweeps";
}

static_assert(divides<counting>);
static_assert(!divides<archetype>, "the archetype is the smallest scalar: it does not divide");

/// The products and quotients of one step with these data at the scenario's state, cold, in
/// `counting`, the trace watching.
template <class Trace = no_trace>
std::uint64_t counted_products(const scenario& sc, const hildreth_data<counting>& data,
                               Trace&& trace = {}) {
  using T = counting;
  const step_dims& d = data.dims;
  std::vector<T> x_unc(static_cast<std::size_t>(d.nu)), K(static_cast<std::size_t>(d.m)),
      lambda(K.size(), T(0)), dU(x_unc.size()), work(static_cast<std::size_t>(polish_work_size(d)));
  std::vector<T> g(K.size(), T(0)), sums(K.size(), T(0));
  std::vector<int> rows(static_cast<std::size_t>(polish_rows_size(d)));
  const hildreth_buffers<T> b{x_unc.data(), K.data(),    lambda.data(), g.data(),
                              dU.data(),    work.data(), rows.data(),   sums.data()};
  const auto in_t = [](const vector<double>& v) {
    std::vector<T> out;
    for (const double e : v) out.emplace_back(e);
    return out;
  };
  const std::vector<T> x = in_t(sc.x), r = in_t(sc.reference), u_prev = in_t(sc.u_prev);
  counting::products = 0;
  (void)hildreth_step(data.view(), b, x.data(), r.data(), u_prev.data(), false, trace);
  return counting::products;
}

/// The products and quotients of one step at the scenario's state, cold, in `counting`,
/// computing the first dU_entries entries of dU (0: all).
std::uint64_t counted_step(const scenario& sc, int dU_entries = 0) {
  const controller_offline off = prepare_controller(sc.problem);
  hildreth_data<counting> data = make_hildreth_data<counting>(off.solver, sc.problem.solver);
  data.dU_entries = dU_entries;
  return counted_products(sc, data);
}

// qmpc solve's work estimate bounds the multiply-accumulates of the step it runs in each
// representation, counted, under the seed's settings and under every option that adds work to
// a sweep or after the sweeps; with the full dual update (each w from scratch) the bound is
// close.
TEST(Archetype, TheWorkEstimateBoundsTheStepsCountedProducts) {
  const scenario base = load_scenario(std::string(QMPC_SCENARIO_DIR) + "/quadcopter_rate.json");
  struct variant {
    std::string name;
    void (*apply)(solver_settings&);
  };
  const std::vector<variant> variants = {
      {"seed", [](solver_settings&) {}},
      {"full", [](solver_settings& s) { s.update = dual_update::full; }},
      {"kkt stop, full",
       [](solver_settings& s) {
         s.stop = stop_rule::kkt;
         s.update = dual_update::full;
       }},
      {"two-sided", [](solver_settings& s) { s.two_sided = true; }},
      {"two-sided, full",
       [](solver_settings& s) {
         s.two_sided = true;
         s.update = dual_update::full;
       }},
      {"relaxation 1.5, full",
       [](solver_settings& s) {
         s.relaxation = 1.5;
         s.update = dual_update::full;
       }},
      {"polish 100", [](solver_settings& s) { s.polish_rounds = 100; }},
      {"polish 100, kkt tolerance 1e-12",
       [](solver_settings& s) {
         s.polish_rounds = 100;
         s.kkt_tolerance = 1e-12;
       }},
  };
  for (const variant& v : variants) {
    scenario sc = base;
    v.apply(sc.problem.solver);
    const std::uint64_t counted = counted_step(sc);
    const double bound = verify::estimate_solve(sc, 1).macs;
    EXPECT_LE(static_cast<double>(counted), bound) << v.name << ": counted " << counted;
    if (v.name == "full") {
      EXPECT_GE(static_cast<double>(counted), 0.9 * bound) << v.name << ": counted " << counted;
    }
  }
}

/// Counts the sweeps a step computes and, of each pair of w's the two-sided sweep computes, those
/// with a negative one (that row's multiplier then takes a product, -w / T_ii).
struct pair_count_trace {
  int sweeps = 0;
  int negative_pairs = 0;
  int w_seen = 0;
  bool pending_negative = false;
  void value(quantity q, const counting& v) {
    if (q != quantity::w) return;
    const bool negative = v < counting(0);
    if (w_seen++ % 2 == 0) {
      pending_negative = negative;
    } else if (pending_negative || negative) {
      ++negative_pairs;
    }
  }
  void sweep_done(int, const counting*, int, const counting&) { ++sweeps; }
};

// Two-sided rows sweep the halved dual: on the quadcopter, whose 36 rows are 18 pairs, a sweep
// with the full update (every sum afresh) takes 18 (18 + 4) products and one for each pair with
// a negative w (its multiplier's quotient -w / T_ii), where the seed's sweep takes 36 (36 + 3):
// each row's sum, its own term, its quotient and the stop test's square. Counted over the whole
// budget (tolerance 0), against what is computed outside the sweeps.
TEST(Archetype, TwoSidedRowsSweepTheHalvedDual) {
  using T = counting;
  scenario sc = load_scenario(std::string(QMPC_SCENARIO_DIR) + "/quadcopter_rate.json");
  sc.problem.solver.update = dual_update::full;
  const controller_offline off = prepare_controller(sc.problem);
  const auto count = [&](bool two_sided, pair_count_trace& trace) {
    solver_settings settings = sc.problem.solver;
    settings.two_sided = two_sided;
    settings.tolerance = 0; // the whole budget
    return counted_products(sc, make_hildreth_data<T>(off.solver, settings), trace);
  };
  const step_dims& d = off.solver.dims;
  const std::uint64_t nu = static_cast<std::uint64_t>(d.nu), m = static_cast<std::uint64_t>(d.m),
                      nx = static_cast<std::uint64_t>(d.nx()), q = static_cast<std::uint64_t>(d.q),
                      p = static_cast<std::uint64_t>(d.p);
  const std::uint64_t outside = nu * (nx + q) + m * (p + nx + nu) + nu * m; // x_unc, K, dU
  pair_count_trace seed, two;
  const std::uint64_t seed_products = count(false, seed), two_products = count(true, two);
  ASSERT_EQ(m, 36U);
  ASSERT_EQ(seed.sweeps, 40);
  ASSERT_EQ(two.sweeps, 40);
  const std::uint64_t mp = m / 2, sweeps = 40;
  EXPECT_EQ(seed_products, outside + sweeps * m * (m + 3));
  EXPECT_EQ(two_products,
            outside + sweeps * mp * (mp + 4) + static_cast<std::uint64_t>(two.negative_pairs));
  EXPECT_GT(two.negative_pairs, 0);
  std::printf("a sweep: seed %llu products, two-sided rows %.1f\n",
              static_cast<unsigned long long>(m * (m + 3)),
              static_cast<double>(two_products - outside) / static_cast<double>(sweeps));
}

// The step a target runs computes only the moves it applies (hildreth_view::dU_entries = p):
// exactly (nu - p) m products fewer on a constrained QP, the later entries' E^-1 M' lambda,
// and none fewer on one without an active limit (dU is the unconstrained optimum, copied).
TEST(Archetype, TheAppliedMovesAloneSaveTheLaterEntriesProducts) {
  const scenario sc = load_scenario(std::string(QMPC_SCENARIO_DIR) + "/quadcopter_rate.json");
  const controller_offline off = prepare_controller(sc.problem);
  const std::int64_t p = off.solver.dims.p, nu = off.solver.dims.nu, m = off.solver.dims.m;
  ASSERT_GT(nu, p);
  const std::uint64_t all = counted_step(sc), applied = counted_step(sc, static_cast<int>(p));
  EXPECT_EQ(all - applied, static_cast<std::uint64_t>((nu - p) * m)) << all << " " << applied;
  EXPECT_EQ(counted_step(sc, static_cast<int>(nu)), all);
  scenario free = sc; // the unconstrained optimum inside every limit: no sweep, no correction
  free.x.setZero();
  free.reference.setZero();
  free.u_prev.setZero();
  EXPECT_EQ(counted_step(free, static_cast<int>(p)), counted_step(free));
}

} // namespace
} // namespace qmpc::test
