// Remedies side by side (remedies.hpp): one check per setting, nothing judged differently.

#include <qmpc/verify/remedies.hpp>

#include <fmt/format.h>

namespace qmpc::verify {

namespace {

std::vector<remedy> remedies_from(const solver_settings& seed, const controller_options& opts) {
  std::vector<remedy> out{{"seed", seed, opts}};
  for (const double omega : {1.2, 1.5, 1.8}) {
    remedy r{fmt::format("relaxation {:g}", omega), seed, opts};
    r.solver.relaxation = omega;
    out.push_back(r);
  }
  remedy two{"two-sided rows", seed, opts};
  two.solver.two_sided = true;
  out.push_back(two);
  for (const int sweeps : {40, 10, 5}) {
    remedy polish{sweeps == 40 ? std::string("polish") : fmt::format("{} sweeps, polish", sweeps),
                  seed, opts};
    polish.solver.polish_rounds = 50;
    // the acceptance test's tolerance: with 1e-4, q15.16 accepted no KKT point on the built-in
    // quadcopter (its move error stayed the seed's); with 1e-2 every step there is within 1%
    polish.solver.kkt_tolerance = 1e-2;
    if (sweeps != 40) polish.solver.max_sweeps = sweeps;
    out.push_back(polish);
  }
  // One sweep from the shifted warm start, then the polish with its acceptance test at 1e-3 (at
  // 1e-2 it keeps the rows the sweeps found; what each gives on the built-in quadcopter, and why
  // q15.16 fails it: README, Remedies; tests/remedies_test.cpp)
  remedy quick{"1 sweep, polish 1e-3, shifted warm", seed, opts};
  quick.solver.max_sweeps = 1;
  quick.solver.polish_rounds = 50;
  quick.solver.kkt_tolerance = 1e-3;
  quick.options.warm_start = true;
  quick.options.shift_warm_start = true;
  out.push_back(quick);
  remedy kkt{"stop kkt 1e-4", seed, opts};
  kkt.solver.stop = stop_rule::kkt;
  kkt.solver.kkt_tolerance = 1e-4;
  out.push_back(kkt);
  remedy warm{"warm start", seed, opts};
  warm.options.warm_start = true;
  out.push_back(warm);
  remedy shifted{"warm start, shifted", seed, opts};
  shifted.options.warm_start = true;
  shifted.options.shift_warm_start = true;
  out.push_back(shifted);
  remedy both{"relaxation 1.5, shifted warm", seed, opts};
  both.solver.relaxation = 1.5;
  both.options.warm_start = true;
  both.options.shift_warm_start = true;
  out.push_back(both);
  return out;
}

} // namespace

std::vector<remedy> default_remedies(const scenario& sc) {
  return remedies_from(sc.problem.solver, sc.problem.options);
}

std::string remedy_names() {
  std::string out;
  const std::vector<remedy> all = remedies_from({}, {});
  for (std::size_t i = 1; i < all.size(); ++i) out += (i > 1 ? "; " : "") + all[i].name;
  return out;
}

scenario with_remedy(const scenario& sc, const remedy& r) {
  scenario variant = sc;
  variant.problem.solver = r.solver;
  variant.problem.options = r.options;
  return variant;
}

std::vector<remedy_result> compare_remedies(const scenario& sc, const check_settings& settings,
                                            const std::vector<remedy>& remedies, int threads) {
  std::vector<remedy_result> out;
  for (const remedy& r : remedies)
    out.push_back({r, run_check(with_remedy(sc, r), settings, threads), std::nullopt});
  return out;
}

work_estimate estimate_remedies(const scenario& sc, const check_settings& settings,
                                const std::vector<remedy>& remedies, bool measured) {
  work_estimate w;
  for (const remedy& r : remedies) {
    w += estimate_check(with_remedy(sc, r), settings, settings.scalars.size());
    if (measured) w += estimate_loop(with_remedy(sc, r));
  }
  w.lowered_by = "--steps, --sweep-cap or the scenario's solver.max_sweeps";
  return w;
}

nlohmann::json to_json(const std::vector<remedy_result>& results) {
  nlohmann::json out = nlohmann::json::array();
  for (const remedy_result& r : results) {
    nlohmann::json reps = nlohmann::json::array();
    for (const representation_check& c : r.report.representations)
      reps.push_back({{"scalar", c.scalar},
                      {"verdict", to_string(c.result)},
                      {"steps", c.steps},
                      {"budget_hits", c.budget_hits},
                      {"polished_steps", c.polished_steps},
                      {"sweeps_p50", c.sweeps.p50},
                      {"sweeps_max", c.sweeps.max},
                      {"worst_move_error", c.worst_move_error},
                      {"worst_du_violation_fraction", c.worst_du.fraction},
                      {"worst_u_violation_fraction", c.worst_u.fraction},
                      {"worst_primal_violation", c.worst_kkt.primal_violation}});
    nlohmann::json cost = nullptr;
    if (r.cost)
      cost = {{"target", r.cost->target},
              {"representation", r.cost->representation},
              {"case", "the closed loop's step with the most sweeps"},
              {"instructions", r.cost->instructions},
              {"modelled_cycles", r.cost->modelled_cycles},
              {"clock_mhz", r.cost->clock_mhz},
              {"step_us_modelled", r.cost->step_us},
              {"bits_match", r.cost->bits_match}};
    out.push_back({{"setting", r.setting.name},
                   {"options", r.report.options},
                   {"target_cost", cost},
                   {"accuracy", r.report.settings.accuracy},
                   {"sweeps_needed",
                    {{"p50", r.report.sweeps_needed.p50},
                     {"p90", r.report.sweeps_needed.p90},
                     {"max", r.report.sweeps_needed.max},
                     {"capped", r.report.sweeps_needed_capped}}},
                   {"representations", reps}});
  }
  return out;
}

} // namespace qmpc::verify
