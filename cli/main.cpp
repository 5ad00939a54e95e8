// qmpc: will this MPC still be right in float or fixed point, and what does each choice cost?

#include "solve.hpp"

#include <qmpc/reports/check.hpp>

#include <qmpc/numerics/builtin_scalars.hpp>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

namespace {

constexpr int exit_bad_input = 2;

int fail(const std::string& message) {
  std::fprintf(stderr, "qmpc: %s\n", message.c_str());
  return exit_bad_input;
}

std::string scalar_help() {
  std::string names;
  for (const auto& n : qmpc::scalar_names()) names += (names.empty() ? "" : ", ") + n;
  return "representation to run (repeatable). Built in: " + names;
}

} // namespace

int main(int argc, char** argv) {
  CLI::App app{"qmpc: checks whether a model predictive controller (Wang's MPC with Hildreth's "
               "QP procedure) stays right in float and Q-format fixed point"};
  app.require_subcommand(1);

  std::string scenario_path;
  std::vector<std::string> scalars;
  bool json = false;
  CLI::App* solve = app.add_subcommand(
      "solve", "Build the QP at the scenario's state and solve it in each representation; judge "
               "each answer by its KKT residuals on the exact QP");
  solve->add_option("scenario", scenario_path, "scenario file (JSON, qmpc_scenario 1)")->required();
  solve->add_option("--scalar", scalars, scalar_help() + " (default: f64 f32 q15.16)");
  solve->add_flag("--json", json, "print one JSON object per representation, every number");

  qmpc::reports::check_settings check_settings;
  std::vector<std::string> check_scalars;
  bool check_json = false;
  int check_steps = -1;
  CLI::App* check = app.add_subcommand(
      "check", "Run the scenario's closed loop (or, with --steps 0, the single QP at its state) in "
               "each representation and say how right it is: verdict, KKT residuals on the exact "
               "QP, constraint violations of applied moves, convergence within the budget, "
               "divergence from the 50-digit reference and fixed-point events");
  check->add_option("scenario", scenario_path, "scenario file (JSON, qmpc_scenario 1)")->required();
  check->add_option("--scalar", check_scalars, scalar_help() + " (default: f64 f32 q15.16 q7.24)");
  check
      ->add_option("--steps", check_steps,
                   "closed-loop steps (default: the scenario's simulation.steps; 0: the single "
                   "QP at the scenario's state)")
      ->check(CLI::Range(0, 1000000));
  check
      ->add_option("--sweep-cap", check_settings.sweep_cap,
                   "most sweeps run in reference precision to count the sweeps Hildreth needs "
                   "(default 20000)")
      ->check(CLI::Range(1, 10000000));
  check->add_flag("--json", check_json, "print every number as one JSON document");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return fail(e.what());
  }

  try {
    if (solve->parsed()) {
      if (scalars.empty()) scalars = {"f64", "f32", "q15.16"};
      for (const auto& s : scalars) (void)qmpc::parse_scalar_name(s); // refuse before any work
      const qmpc::scenario sc = qmpc::load_scenario(scenario_path);
      for (const auto& w : sc.warnings) std::fprintf(stderr, "qmpc: warning: %s\n", w.c_str());
      const qmpc::cli::solve_report rep = qmpc::cli::run_solve(sc, scalars);
      if (json) {
        std::cout << qmpc::cli::to_json(rep).dump(2) << '\n';
      } else {
        std::cout << qmpc::cli::to_text(rep);
      }
    }
    if (check->parsed()) {
      if (!check_scalars.empty()) check_settings.scalars = check_scalars;
      for (const auto& s : check_settings.scalars) (void)qmpc::parse_scalar_name(s);
      check_settings.steps = check_steps;
      const qmpc::scenario sc = qmpc::load_scenario(scenario_path);
      for (const auto& w : sc.warnings) std::fprintf(stderr, "qmpc: warning: %s\n", w.c_str());
      const qmpc::reports::check_report rep = qmpc::reports::run_check(sc, check_settings);
      if (check_json) {
        std::cout << qmpc::reports::to_json(rep).dump(2) << '\n';
      } else {
        std::cout << qmpc::reports::to_text(rep);
      }
    }
  } catch (const qmpc::scenario_error& e) {
    return fail(e.what());
  } catch (const qmpc::scalar_name_error& e) {
    return fail(std::string("--scalar: ") + e.what());
  } catch (const qmpc::setup_error& e) {
    return fail(scenario_path + ": " + e.what());
  } catch (const std::exception& e) {
    return fail(scenario_path + ": " + e.what());
  }
  return 0;
}
