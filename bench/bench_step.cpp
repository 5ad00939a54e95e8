// The controller step on the host, at the states the target measurement uses (qmpc cost): the
// built-in quadcopter scenario's first unconstrained step, first constrained step and first step
// with the most sweeps, in f64, f32, q15.16 and q7.8 (the same controller_step, no trace). For
// the host's own figures only: x86 has a double FPU, so these say nothing about a Cortex-M.
// Report them as ratios measured in one run.
//
// loop/<scalar>/<update>: the whole closed loop of the same scenario (150 QPs), recorded once in
// the representation; each iteration solves every constrained QP of it again from its recorded
// state (cold, as the seed), with the dual update named (incremental: g = T lambda kept up to
// date; full: every w from scratch; whole_budget: incremental with the stop test off, so that
// every representation does the same 40 sweeps a QP: its step is given a trace that records
// nothing but, being a trace, keeps a Q format from ending the sweeps early where a sweep changed
// no lambda_i, repeats_are_exact), then remedies with the incremental update,
// set as `qmpc check --remedies` sets them (verify::default_remedies): relaxation_1.5,
// stop_kkt_1e-4, two_sided, polish and 5_sweeps_polish (40 or 5 sweeps, then the KKT system solved
// on the guessed active set), shifted_warm_1_sweeps_polish_1e-3 (each QP from the lambda the closed
// loop had before it), and N_sweeps_polish_1e-3, the last one cold after N sweeps. Time per QP is
// the iteration time / the QPs counted.
//   build/release/bench/bench_step --benchmark_min_time=0.2

#include <qmpc/core/controller.hpp>
#include <qmpc/numerics/fixed.hpp>
#include <qmpc/target/measure.hpp>
#include <qmpc/verify/remedies.hpp>

#include <benchmark/benchmark.h>

#include <bit>
#include <cstring>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#ifndef QMPC_SCENARIO_DIR
#error "QMPC_SCENARIO_DIR is set by bench/CMakeLists.txt"
#endif

namespace {

using namespace qmpc;

template <class T>
T from_bits(std::int64_t raw) {
  if constexpr (scalar_traits<T>::kind == scalar_kind::fixed_point) {
    return T::from_raw(static_cast<typename T::rep>(raw));
  } else if constexpr (sizeof(T) == 8) {
    return std::bit_cast<T>(raw);
  } else {
    return std::bit_cast<T>(static_cast<std::uint32_t>(raw));
  }
}

template <class T>
std::vector<T> values(const std::vector<std::int64_t>& raw) {
  std::vector<T> v;
  for (const std::int64_t r : raw) v.push_back(from_bits<T>(r));
  return v;
}

template <class T>
void step(benchmark::State& state, const char* name, std::size_t which) {
  const scenario sc = load_scenario(std::string(QMPC_SCENARIO_DIR) + "/quadcopter_rate.json");
  const std::vector<target::step_case> cases = target::recorded_cases(sc, parse_scalar_name(name));
  const target::step_case& c = cases[which];
  const controller_data<T> data = make_controller_data<T>(prepare_controller(sc.problem));
  hildreth_workspace<T> ws(data.solver.dims);
  const std::vector<T> xm = values<T>(c.xm), r = values<T>(c.r);
  const std::vector<T> xm_prev0 = values<T>(c.xm_prev), u_prev0 = values<T>(c.u_prev);
  std::vector<T> x(static_cast<std::size_t>(data.solver.dims.nx())),
      xm_prev = xm_prev0, u_prev = u_prev0, u(u_prev0.size()), du(u_prev0.size());
  int sweeps = 0;
  for (auto _ : state) {
    xm_prev = xm_prev0; // the recorded state again (no allocation: same sizes)
    u_prev = u_prev0;
    const controller_buffers<T> b{ws.buffers(),  x.data(), xm_prev.data(),
                                  u_prev.data(), u.data(), du.data()};
    const controller_outcome<T> o = controller_step(data.view(), b, xm.data(), r.data());
    sweeps = o.sweeps;
    benchmark::DoNotOptimize(ws.dU.data());
  }
  state.SetLabel(c.name + ", " + std::to_string(sweeps) + " sweeps");
}

/// One recorded step: the controller's state before it (lambda: what a warm start starts from).
template <class T>
struct recorded_step {
  std::vector<T> xm, xm_prev, u_prev, lambda;
};

/// A trace that records nothing, as no_trace, but is another type: the step computes every sweep
/// of the budget (repeats_are_exact<T, no_trace> is what lets a Q format end the repeats).
struct every_sweep : no_trace {};

template <class T>
void loop(benchmark::State& state, verify::remedy setting, bool whole_budget) {
  const scenario sc = load_scenario(std::string(QMPC_SCENARIO_DIR) + "/quadcopter_rate.json");
  controller_offline off = prepare_controller(sc.problem);
  off.settings = setting.solver;
  off.options = setting.options;
  const controller_data<T> data = make_controller_data<T>(off);
  // the loop once, recording the constrained steps' states
  const closed_loop_setup setup = closed_loop_from(sc, sc.steps);
  std::vector<recorded_step<T>> steps;
  {
    mpc_controller<T> ctrl(data, matrix_cast<T>(setup.xm_prev), matrix_cast<T>(setup.u_prev));
    const vector<T> r = matrix_cast<T>(setup.reference);
    vector<T> up = matrix_cast<T>(setup.u_prev); // u(k-1)
    run_plant_loop<double>(
        sc.problem, setup,
        [&](int, const vector<double>& xm, const vector<double>& xm_prev, const vector<double>&) {
          recorded_step<T> rec;
          const vector<T> xt = matrix_cast<T>(xm);
          rec.xm.assign(xt.data(), xt.data() + xt.size());
          const vector<T> pt = matrix_cast<T>(xm_prev);
          rec.xm_prev.assign(pt.data(), pt.data() + pt.size());
          rec.u_prev.assign(up.data(), up.data() + up.size());
          const vector<T>& lam = ctrl.workspace().lambda;
          rec.lambda.assign(lam.data(), lam.data() + lam.size());
          const controller_outcome<T> o = ctrl.step(xt, r);
          up = ctrl.applied_input();
          if (o.status != hildreth_status::unconstrained_optimal) steps.push_back(std::move(rec));
          return matrix_cast<double>(ctrl.applied_input()).eval();
        });
  }
  hildreth_workspace<T> ws(data.solver.dims);
  const vector<T> rv = matrix_cast<T>(setup.reference);
  std::vector<T> x(static_cast<std::size_t>(data.solver.dims.nx())), u(steps.front().u_prev.size()),
      du(u.size()), xm_prev, u_prev;
  long sweeps = 0, computed = 0;
  every_sweep all;
  for (auto _ : state) {
    for (const recorded_step<T>& s : steps) {
      xm_prev = s.xm_prev;
      u_prev = s.u_prev;
      // cold (the seed), or the lambda the closed loop had before this step (a warm start; the
      // step shifts it when the setting says so)
      for (Eigen::Index i = 0; i < ws.lambda.size(); ++i)
        ws.lambda(i) = data.options.warm_start ? s.lambda[static_cast<std::size_t>(i)] : T(0);
      const controller_buffers<T> b{ws.buffers(),  x.data(), xm_prev.data(),
                                    u_prev.data(), u.data(), du.data()};
      const controller_outcome<T> o =
          whole_budget ? controller_step(data.view(), b, s.xm.data(), rv.data(), all)
                       : controller_step(data.view(), b, s.xm.data(), rv.data());
      sweeps += o.sweeps;
      computed += o.computed_sweeps;
      benchmark::DoNotOptimize(ws.dU.data());
    }
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(steps.size()));
  const long passes = std::max<long>(1, static_cast<long>(state.iterations()));
  state.SetLabel(std::to_string(steps.size()) + " constrained QPs, " +
                 std::to_string(sweeps / passes) + " sweeps a pass (" +
                 std::to_string(computed / passes) + " computed)");
}

template <class T>
void register_for(const char* name) {
  const scenario sc = load_scenario(std::string(QMPC_SCENARIO_DIR) + "/quadcopter_rate.json");
  // one benchmark per recorded case (the loop's cases merge when one step is several)
  const std::size_t n = target::recorded_cases(sc, parse_scalar_name(name)).size();
  for (std::size_t i = 0; i < n; ++i)
    benchmark::RegisterBenchmark(("step/" + std::string(name) + "/" + std::to_string(i)).c_str(),
                                 step<T>, name, i);
  // the seed's procedure with each update, then remedies (with the incremental update)
  std::vector<std::tuple<std::string, verify::remedy, bool>> settings;
  for (const dual_update u : {dual_update::full, dual_update::incremental}) {
    verify::remedy s{"seed", {}, {}};
    s.solver.update = u;
    settings.emplace_back(to_string(u), s, false);
  }
  // the seed's procedure with the stop test off (tolerance 0): every constrained QP runs the
  // whole budget of 40 sweeps, the same work in every representation (q15.16 and q7.8 already do
  // on the built-in scenario's loop; f64 and f32 stop earlier on some QPs)
  {
    verify::remedy s{"seed, whole budget", {}, {}};
    s.solver.tolerance = 0;
    settings.emplace_back("whole_budget", s, true);
  }
  // the remedies as `qmpc check --remedies` names and sets them (verify/src/remedies.cpp)
  const std::vector<verify::remedy> remedies = verify::default_remedies(sc);
  const auto named = [&](const std::string& remedy_name) {
    for (const verify::remedy& r : remedies)
      if (r.name == remedy_name) return r;
    throw std::runtime_error("bench_step: no remedy named " + remedy_name);
  };
  for (const auto& [label, remedy_name] : std::vector<std::pair<std::string, std::string>>{
           {"relaxation_1.5", "relaxation 1.5"},
           {"stop_kkt_1e-4", "stop kkt 1e-4"},
           {"two_sided", "two-sided rows"},
           {"polish", "polish"},
           {"5_sweeps_polish", "5 sweeps, polish"},
           {"shifted_warm_1_sweeps_polish_1e-3", "1 sweep, polish 1e-3, shifted warm"}})
    settings.emplace_back(label, named(remedy_name), false);
  // the last one cold, after 1 and 2 sweeps: what the shifted warm start buys
  for (const int sweeps : {1, 2}) {
    verify::remedy cold = named("1 sweep, polish 1e-3, shifted warm");
    cold.solver.max_sweeps = sweeps;
    cold.options = {};
    settings.emplace_back(std::to_string(sweeps) + "_sweeps_polish_1e-3", cold, false);
  }
  for (const auto& [label, s, whole] : settings)
    benchmark::RegisterBenchmark(("loop/" + std::string(name) + "/" + label).c_str(), loop<T>, s,
                                 whole);
}

void register_all() {
  register_for<double>("f64");
  register_for<float>("f32");
  register_for<fixed<15, 16>>("q15.16");
  register_for<fixed<7, 8>>("q7.8");
}

} // namespace

int main(int argc, char** argv) {
  register_all();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
