#include "app.hpp"

#include "certify_cmd.hpp"
#include "gate_cmd.hpp"
#include "output.hpp"
#include "progress.hpp"
#include "report_cmd.hpp"
#include "target_cmd.hpp"

#include <qmpc/numerics/scalar_names.hpp>
#include <qmpc/reports/gate.hpp>
#include <qmpc/reports/report.hpp>
#include <qmpc/reports/text.hpp>
#include <qmpc/target/export.hpp>
#include <qmpc/target/measure.hpp>
#include <qmpc/verify/cancel.hpp>
#include <qmpc/verify/check.hpp>
#include <qmpc/verify/remedies.hpp>
#include <qmpc/verify/work.hpp>

#include <CLI/CLI.hpp>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <iostream>
#include <limits>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace qmpc::cli {
namespace {

std::string output_help() {
  return "write the output to this file instead of stdout: replaced whole or not at all (a symlink "
         "is followed; a device or FIFO is written to; - is stdout)";
}

std::string max_work_help(bool printed = true) {
  return std::string("refuse to start when the run may take more than this many "
                     "multiply-accumulates (") +
         (printed ? "the bound is printed on a terminal; " : "") + "default: no cap)";
}

/// A number option's check: finite and within [lo, hi] (or above lo, with lo_open). CLI11's own
/// PositiveNumber and Range let "nan" through, as every comparison with NaN is false.
CLI::Validator finite_number(double lo, double hi, bool lo_open, const std::string& expected) {
  return CLI::Validator(
      [=](std::string& input) {
        char* end = nullptr;
        const double v = std::strtod(input.c_str(), &end);
        const bool number = end != input.c_str() && *end == '\0' && std::isfinite(v);
        if (!number || (lo_open ? !(v > lo) : !(v >= lo)) || !(v <= hi))
          return "expected " + expected + ", found '" + printable(input) + "'";
        return std::string();
      },
      "NUMBER");
}

CLI::Validator positive_number() {
  return finite_number(0, std::numeric_limits<double>::max(), true, "a positive number");
}

int default_threads() {
  return static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
}

std::string scalar_help() {
  return "representation to run (repeatable): " + std::string(scalar_name_grammar) +
         "; every Q format runs";
}

/// One line, whatever the message holds.
std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

/// export, cost and recommend, their options bound to `r`.
std::vector<CLI::App*> add_target_commands(CLI::App& app, target_request& r) {
  CLI::App* export_cmd = app.add_subcommand(
      "export", "Write the scenario's controller for firmware: qmpc_controller.hpp (the offline "
                "data as constant arrays of the exact values the host rounded into the type, and "
                "the entry point) and the portable headers of the step it calls");
  export_cmd->add_option("scenario", r.scenario, "scenario file (JSON, qmpc_scenario 1)")
      ->required();
  export_cmd->add_option("--scalar", r.scalar,
                         "representation: f64, f32 or a Q format of at most "
                         "32 bits (default q15.16)");
  export_cmd->add_option("--out", r.out_dir, "output directory (default qmpc-controller)");

  CLI::App* cost = app.add_subcommand(
      "cost", "Measure one representation's controller step on a Cortex-M in QEMU: the exact "
              "instruction count of a step at the closed loop's unconstrained, constrained and "
              "worst-sweeps states, by function and instruction class, modelled cycles, "
              "footprint, and the target's answer compared bit for bit with the host's");
  cost->add_option("scenario", r.scenario, "scenario file (JSON, qmpc_scenario 1)")->required();
  cost->add_option("--scalar", r.scalar, "representation (default q15.16)");
  cost->add_option("--target", r.target,
                   "one of " + target::target_names() + " (default cortex-m4f)");
  cost->add_option("--sweeps", r.sweeps, "sweep budget instead of the scenario's")
      ->check(CLI::Range(1, 1000000));
  cost->add_flag("--warm-start", r.warm_start, "start each step's sweeps from the previous lambda");
  cost->add_flag("--json", r.json, "print every number as JSON");
  cost->add_option("--output", r.output, "write the output to this file instead of stdout");

  CLI::App* recommend = app.add_subcommand(
      "recommend", "Float or fixed point for this target: every candidate judged over the closed "
                   "loop at the scenario's budget and at the budget the accuracy needs, cold and "
                   "warm started; the accurate ones measured on the target; a ranked table and "
                   "a recommendation with its reasons");
  recommend->add_option("scenario", r.scenario, "scenario file (JSON, qmpc_scenario 1)")
      ->required();
  recommend->add_option("--target", r.target,
                        "one of " + target::target_names() + " (default cortex-m4f)");
  recommend
      ->add_option("--clock-mhz", r.clock_mhz,
                   "the part's clock (default: " + target::typical_clocks() + ")")
      ->check(positive_number());
  recommend->add_option("--rate-hz", r.rate_hz, "control rate (default 250)")
      ->check(positive_number());
  recommend
      ->add_option("--accuracy", r.accuracy,
                   "applied move within this fraction of the smallest rate limit of the exact "
                   "optimum (default 0.01)")
      ->check(finite_number(1e-12, 1e6, false, "a number from 1e-12 to 1e6"));
  recommend
      ->add_option("--monte-carlo", r.monte_carlo,
                   "with an envelope: judge each candidate on this many samples too (default 8)")
      ->check(CLI::Range(0, 100000));
  recommend->add_option("--seed", r.seed, "Monte-Carlo seed (default 1)");
  recommend->add_option("--threads", r.threads, "worker threads (default: one per core)")
      ->check(CLI::Range(1, 256));
  recommend->add_flag("--require-proven", r.require_proven,
                      "a candidate fits only when qmpc certify proves its step overflow-free "
                      "over the scenario's envelope (cold start; Q formats, f32 and f64: f16 "
                      "and bf16 have no certificate and are not held to it)");
  recommend->add_option("--max-work", r.max_work, max_work_help(false))->check(positive_number());
  recommend->add_flag("--json", r.json, "print every number as JSON");
  recommend->add_option("--output", r.output, "write the output to this file instead of stdout");
  return {export_cmd, cost, recommend};
}

} // namespace

int run_app(int argc, char** argv, std::ostream& out, std::ostream& err, bool err_is_terminal) {
  CLI::App app{"qmpc: checks whether a model predictive controller (Wang's MPC with Hildreth's "
               "QP procedure) stays right in float and Q-format fixed point"};
  app.require_subcommand(1);
  app.set_version_flag("--version", [] {
    const reports::gate::environment e = reports::gate::this_environment();
    return "qmpc " + e.qmpc + "\ncompiler: " + e.compiler + "\nflags: " + e.flags +
           " -ffp-contract=" + e.fp_contract + "\nhost: " + e.host +
           "\nplotting library: " + reports::plot_library_dir();
  });

  std::string scenario_path;
  std::string output_path;
  std::vector<std::string> scalars;
  bool json = false;
  CLI::App* solve = app.add_subcommand(
      "solve", "Build the QP at the scenario's state and solve it in each representation; judge "
               "each answer by its KKT residuals on the exact QP");
  solve->add_option("scenario", scenario_path, "scenario file (JSON, qmpc_scenario 1)")->required();
  solve->add_option("--scalar", scalars, scalar_help() + " (default: f64 f32 q15.16)");
  solve->add_flag("--json", json, "print one JSON object per representation, every number");
  solve->add_option("--output", output_path, output_help());
  double max_work = 0;
  solve->add_option("--max-work", max_work, max_work_help(false))->check(positive_number());

  verify::check_settings check_settings;
  int check_steps = -1;
  CLI::App* check = app.add_subcommand(
      "check", "Run the scenario's closed loop (or, with --steps 0, the single QP at its state) in "
               "each representation and say how right it is: verdict, KKT residuals on the exact "
               "QP, constraint violations of applied moves, convergence within the budget, "
               "divergence from the 50-digit reference and fixed-point events");
  check->add_option("scenario", scenario_path, "scenario file (JSON, qmpc_scenario 1)")->required();
  check->add_option("--scalar", scalars, scalar_help() + " (default: f64 f32 q15.16 q7.24)");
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
  int check_threads = 0;
  check
      ->add_option("--threads", check_threads,
                   "worker threads for the representations (default: one per core; the output "
                   "does not depend on it)")
      ->check(CLI::Range(1, 256));
  check->add_option("--max-work", max_work, max_work_help())->check(positive_number());
  bool check_remedies = false;
  check->add_flag("--remedies", check_remedies,
                  "run the check with the seed's settings and with each named remedy (" +
                      verify::remedy_names() +
                      ") and compare them side by side (default representation: f64)");
  std::string remedies_target;
  check->add_option("--target", remedies_target,
                    "with --remedies: also count each setting's step on this Cortex-M in QEMU (" +
                        target::target_names() +
                        "; the closed loop's step with the most sweeps, in the first "
                        "representation)");
  check->add_flag("--json", json, "print every number as one JSON document");
  check->add_option("--output", output_path, output_help());

  report_request report_req;
  std::string seed_text;
  CLI::App* report = app.add_subcommand(
      "report", "Write the accuracy report of one or more scenarios: index.html (plots, opens "
                "offline), report.md, report.json (every number) and CSV files, with the closed "
                "loop and per-step checks in every representation, ranges, a precision sweep over "
                "Q formats and, with --monte-carlo, runs from the scenario's envelope");
  report->add_option("scenario", report_req.scenarios, "scenario files (JSON, qmpc_scenario 1)")
      ->required();
  report->add_option("--scalar", scalars, scalar_help() + " (default: f64 f32 q15.16 q7.24)");
  report
      ->add_option("--steps", report_req.settings.steps,
                   "closed-loop steps (default: each scenario's simulation.steps)")
      ->check(CLI::Range(0, 1000000));
  report
      ->add_option("--monte-carlo", report_req.settings.monte_carlo,
                   "runs with initial state, reference and u(k-1) drawn from the envelope")
      ->check(CLI::Range(0, 10000000));
  report->add_option("--seed", seed_text, "Monte-Carlo seed (default 1)");
  report->add_option("--shard", report_req.shard,
                     "compute part K of N (K/N) of the report and write it as one JSON file, for "
                     "qmpc merge");
  report
      ->add_option("--threads", report_req.settings.threads,
                   "worker threads (default: one per core)")
      ->check(CLI::Range(1, 256));
  report->add_flag("--no-precision-sweep", report_req.no_precision_sweep,
                   "leave out the sweep over Q formats");
  report
      ->add_option("--sweep-word", report_req.sweep_word,
                   "word length of the precision sweep, which runs every split of it into "
                   "integer and fraction bits (default 32)")
      ->check(CLI::IsMember({16, 32}));
  report->add_option("--out", report_req.out,
                     "report directory (default qmpc-report), or with --shard the part's file "
                     "(default qmpc-part-K-of-N.json)");
  report->add_option("--max-work", report_req.max_work, max_work_help())->check(positive_number());
  report->add_flag("--remedies", report_req.remedies,
                   "also compare the named remedies with the seed's settings, each scenario's "
                   "closed loop checked once per setting (" +
                       verify::remedy_names() +
                       "); with --target, each setting's step counted "
                       "on the target in the first representation");
  report->add_option("--target", report_req.target,
                     "also measure on this Cortex-M and recommend a representation (qmpc "
                     "recommend), as each scenario's first section");
  report->add_option("--clock-mhz", report_req.clock_mhz, "with --target: the part's clock")
      ->check(positive_number());
  report->add_option("--rate-hz", report_req.rate_hz, "with --target: the control rate (250)")
      ->check(positive_number());

  std::vector<std::string> merge_parts;
  std::string merge_out;
  CLI::App* merge = app.add_subcommand(
      "merge", "Combine the parts written by qmpc report --shard K/N into the report a single run "
               "would have written (the same report.json, byte for byte)");
  merge->add_option("part", merge_parts, "part files (all N of them, any order)")->required();
  merge->add_option("--out", merge_out, "report directory (default qmpc-report)");

  gate_request gate_req;
  CLI::App* gate = app.add_subcommand(
      "gate", "The CI regression gate: measure each scenario in each representation, compare "
              "every metric with a committed baseline under its tolerance and check the config's "
              "requirements; exit 0 pass, 1 a regression or a broken requirement, 2 bad input");
  gate->add_option("scenario", gate_req.scenarios, "scenario files (JSON, qmpc_scenario 1)")
      ->required();
  gate->add_option("--baseline", gate_req.baseline,
                   "the baseline file (JSON, sorted keys, one metric per line)")
      ->required();
  gate->add_option("--scalar", gate_req.scalars,
                   "representation (repeatable), SCALAR or LABEL=SCALAR: the label is what the "
                   "baseline remembers (default: the config's, or f64 f32 q15.16 q7.24)");
  gate->add_option("--config", gate_req.config,
                   "gate config (JSON, \"qmpc_gate\": 1): tolerances, requirements, Monte Carlo");
  gate->add_option("--junit", gate_req.junit, "write JUnit XML here");
  gate->add_option("--markdown", gate_req.markdown, "write the Markdown summary here");
  gate->add_option("--json", gate_req.json, "write every number as JSON here");
  gate->add_flag("--update-baseline", gate_req.update_baseline,
                 "write the baseline from this run (and show what it changes) instead of gating");
  gate->add_option("--threads", gate_req.threads, "worker threads (default: one per core)")
      ->check(CLI::Range(1, 256));
  gate->add_option("--max-work", gate_req.max_work, max_work_help())->check(positive_number());

  target_request target_req;
  const std::vector<CLI::App*> target_subcommands = add_target_commands(app, target_req);

  certify_request certify_req;
  CLI::App* certify = app.add_subcommand(
      "certify",
      "Prove (or fail to prove) that the controller step in a Q format (or f32 or "
      "f64) never overflows anywhere in the scenario's envelope: sound bounds on "
      "every stored quantity of one step at every sweep of the budget, the integer "
      "bits each needs, the smallest Q format of the word that is proven, the worst values a "
      "sampled run observes next to each bound, and each closed-loop step's distance "
      "to the optimum a posteriori; exit 0 proven, 1 not proven. With --check FILE: "
      "re-derive every bound of a certificate independently; exit 0 pass, 1 fail");
  CLI::Option* const certify_scenario =
      certify->add_option("scenario", certify_req.scenario, "scenario file with an envelope");
  CLI::Option* const certify_scalar =
      certify->add_option("--scalar", certify_req.scalar,
                          "the Q format, f32 or f64 (default q15.16; floating point with every "
                          "operation rounded to nearest)");
  CLI::Option* const certify_out = certify->add_option(
      "--out", certify_req.out,
      "write the certificate (JSON: the rounded data as integers, the envelope, "
      "each bound with its argument and constants) to this file");
  CLI::Option* const certify_check =
      certify->add_option("--check", certify_req.check, "check this certificate file instead");
  CLI::Option* const certify_word =
      certify
          ->add_option("--word", certify_req.word,
                       "search every split of this word length for the smallest proven format "
                       "(default: the format's storage)")
          ->check(CLI::IsMember({16, 32, 64}));
  CLI::Option* const certify_no_word = certify->add_flag("--no-word-search", certify_req.no_word,
                                                         "leave out the search over splits");
  CLI::Option* const certify_samples =
      certify
          ->add_option("--samples", certify_req.samples,
                       "interior points of the envelope sampled besides its corners (default 256)")
          ->check(CLI::Range(0, 10000000));
  CLI::Option* const certify_seed =
      certify->add_option("--seed", certify_req.seed, "the samples' seed (default 1)");
  CLI::Option* const certify_no_corners =
      certify->add_flag("--no-corners", certify_req.no_corners,
                        "leave the envelope's corners out of the sampled run");
  CLI::Option* const certify_json =
      certify->add_flag("--json", certify_req.json, "print the certificate instead of the summary");
  CLI::Option* const certify_max_work =
      certify->add_option("--max-work", certify_req.max_work, max_work_help(false))
          ->check(positive_number());
  // --check reads a certificate file: what makes one has no meaning beside it
  for (CLI::Option* o :
       {certify_scenario, certify_scalar, certify_out, certify_word, certify_no_word,
        certify_samples, certify_seed, certify_no_corners, certify_json, certify_max_work})
    certify_check->excludes(o);

  const auto fail = [&](const std::string& message) {
    err << "qmpc: " << one_line(message) << '\n';
    return exit_bad_input;
  };
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForVersion& e) {
    out << e.what() << '\n';
    return exit_ok;
  } catch (const CLI::CallForHelp&) {
    out << app.help();
    return exit_ok;
  } catch (const CLI::CallForAllHelp&) {
    out << app.help("", CLI::AppFormatMode::All);
    return exit_ok;
  } catch (const CLI::ExcludesError& e) { // CLI11 says "A excludes B"
    const std::string what = e.what();
    const std::size_t at = what.find(" excludes ");
    if (at == std::string::npos) return fail(what);
    return fail(what.substr(0, at) + ": expected no " + what.substr(at + 10) + " with it");
  } catch (const CLI::ParseError& e) {
    if (app.get_subcommands().empty()) {
      // no subcommand, or a word or option that is none (CLI11 says "A subcommand is required")
      std::string names;
      for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; }))
        names += (names.empty() ? "" : ", ") + sub->get_name();
      return fail((argc < 2 ? std::string() : "'" + printable(argv[1]) + "': ") +
                  "expected a subcommand: " + names + " (qmpc --help says what each does)");
    }
    return fail(e.what());
  }
  std::vector<CLI::App*> subcommands = {solve, check, report, merge, gate, certify};
  for (CLI::App* sub : target_subcommands) subcommands.push_back(sub);
  for (CLI::App* sub : subcommands) {
    if (sub->parsed() && sub->get_help_ptr() != nullptr && sub->get_help_ptr()->count() > 0) {
      out << sub->help();
      return exit_ok;
    }
  }

  try {
    std::string text;
    if (solve->parsed()) {
      if (scalars.empty()) scalars = {"f64", "f32", "q15.16"};
      for (const auto& s : scalars) (void)parse_scalar_name(s); // refuse before any work
      const scenario sc = load_scenario(scenario_path);
      for (const auto& w : sc.warnings) err << "qmpc: warning: " << one_line(w) << '\n';
      if (!output_path.empty()) check_output(output_path); // refused before any work
      try {
        verify::require_within(verify::estimate_solve(sc, scalars.size()), max_work, "--max-work");
      } catch (const verify::over_work_cap& e) {
        return fail("--max-work: " + std::string(e.what()));
      }
      const verify::solve_report rep = verify::run_solve(sc, scalars);
      text = json ? reports::to_json(rep).dump(2) + "\n" : reports::to_text(rep);
    } else if (check->parsed()) {
      if (!scalars.empty()) check_settings.scalars = scalars;
      if (check_remedies && scalars.empty()) check_settings.scalars = {"f64"};
      for (const auto& s : check_settings.scalars) (void)parse_scalar_name(s);
      check_settings.steps = check_steps;
      const scenario sc = load_scenario(scenario_path);
      for (const auto& w : sc.warnings) err << "qmpc: warning: " << one_line(w) << '\n';
      if (!output_path.empty()) check_output(output_path); // refused before any work
      if (!remedies_target.empty() && !check_remedies)
        return fail("--target: expected --remedies with it (qmpc cost measures one setting)");
      std::optional<target::toolchain> tools;
      const target::target_spec* remedy_target = nullptr;
      if (!remedies_target.empty()) {
        remedy_target = &target_named(remedies_target); // toolchain_error: one line, exit 2
        tools = target::find_toolchain();               // before any work
      }
      verify::work_estimate work =
          check_remedies
              ? verify::estimate_remedies(sc, check_settings, verify::default_remedies(sc),
                                          tools.has_value())
              : verify::estimate_check(sc, check_settings, check_settings.scalars.size());
      work.lowered_by = "--steps, --sweep-cap or the scenario's solver.max_sweeps";
      try {
        verify::require_within(work, max_work, "--max-work");
      } catch (const verify::over_work_cap& e) {
        return fail("--max-work: " + std::string(e.what()));
      }
      std::function<void(std::size_t, std::size_t)> progress;
      if (err_is_terminal) {
        err << "qmpc check: " << work.describe() << '\n';
        progress = progress_bar(&err, "qmpc check");
      }
      const int threads = check_threads > 0 ? check_threads : default_threads();
      if (check_remedies) {
        auto results =
            verify::compare_remedies(sc, check_settings, verify::default_remedies(sc), threads);
        if (remedy_target != nullptr)
          target::measure_remedies(sc, results, parse_scalar_name(check_settings.scalars.front()),
                                   *remedy_target, *tools, threads);
        text = json ? verify::to_json(results).dump(2) + "\n" : reports::to_text(results);
      } else {
        const verify::check_report rep = verify::run_check(sc, check_settings, threads, progress);
        text = json ? verify::to_json(rep).dump(2) + "\n" : reports::to_text(rep);
      }
    }
    if (report->parsed()) {
      scenario_path = report_req.scenarios.size() == 1 ? report_req.scenarios.front() : "report";
      if (!scalars.empty()) report_req.settings.scalars = scalars;
      for (const auto& s : report_req.settings.scalars) (void)parse_scalar_name(s);
      if (!seed_text.empty()) {
        const char* end = seed_text.data() + seed_text.size();
        const auto [ptr, ec] = std::from_chars(seed_text.data(), end, report_req.settings.seed);
        if (ec != std::errc() || ptr != end)
          return fail("--seed: expected an integer from 0 to 18446744073709551615, found '" +
                      printable(seed_text) + "'");
      }
      std::string written;
      try {
        written = run_report(report_req, out, err, err_is_terminal);
      } catch (const verify::over_work_cap& e) {
        return fail("--max-work: " + std::string(e.what()));
      }
      out << "qmpc: wrote " << written << '\n';
      return exit_ok;
    }
    if (gate->parsed()) {
      scenario_path = gate_req.scenarios.size() == 1 ? gate_req.scenarios.front() : "gate";
      try {
        return run_gate(gate_req, out, err, err_is_terminal);
      } catch (const verify::over_work_cap& e) {
        return fail("--max-work: " + std::string(e.what()));
      }
    }
    for (std::size_t i = 0; i < target_subcommands.size(); ++i)
      if (target_subcommands[i]->parsed()) {
        target_req.what =
            std::array{target_request::command::export_controller, target_request::command::cost,
                       target_request::command::recommend}[i];
        scenario_path = target_req.scenario;
        try {
          return run_target_command(target_req, out, err);
        } catch (const verify::over_work_cap& e) {
          return fail("--max-work: " + std::string(e.what()));
        }
      }
    if (certify->parsed()) {
      scenario_path = certify_req.check.empty() ? certify_req.scenario : certify_req.check;
      try {
        return run_certify(certify_req, out);
      } catch (const verify::over_work_cap& e) {
        return fail("--max-work: " + std::string(e.what()));
      }
    }
    if (merge->parsed()) {
      scenario_path = "merge";
      const std::string written = run_merge(merge_parts, merge_out); // (before any output)
      out << "qmpc: wrote " << written << '\n';
      return exit_ok;
    }
    write_output(output_path.empty() ? "-" : output_path, text, out);
  } catch (const verify::cancelled& e) {
    err << "qmpc: stopped by signal " << e.signal() << "; nothing was written\n";
    return 128 + e.signal();
  } catch (const scenario_error& e) {
    return fail(e.what());
  } catch (const scalar_name_error& e) {
    return fail(std::string("--scalar: ") + e.what());
  } catch (const setup_error& e) {
    return fail(scenario_path + ": " + e.what());
  } catch (const output_error& e) {
    return fail(e.what());
  } catch (const reports::report_error& e) {
    return fail(e.what());
  } catch (const reports::gate::gate_error& e) {
    return fail(e.what());
  } catch (const target::toolchain_error& e) {
    return fail(e.what());
  } catch (const certify_input_error& e) {
    return fail(e.what());
  } catch (const target::export_error& e) {
    return fail("--scalar: " + std::string(e.what()));
  } catch (const std::exception& e) {
    return fail(scenario_path + ": " + e.what());
  }
  return exit_ok;
}

} // namespace qmpc::cli
