// Fuzz harness 3: every input path of the CLI. The first byte picks the path:
//  0-4: the bytes are a scenario file's text: parsed and validated; a valid small scenario is
//       then solved and checked (one step);
//  5:   the bytes are a scalar name: parsed, then looked up among the built-in scalars;
//  6:   the bytes are a gate config and a gate baseline: each is read, or refused in one line
//       naming the file;
//  7:   the bytes are a command line (arguments separated by NUL): the whole program runs on
//       it; the argument "@" stands for a shipped scenario; --output and --out always point
//       to an unwritable path (fuzzed arguments never write files; report and merge get one
//       when none is given), check and report run one step unless --steps is given, report
//       leaves out the precision sweep and draws at most two Monte-Carlo samples; the gate's
//       outputs and baseline go to the unwritable path too, and it may exit 1 (a failing gate);
//       cost and recommend find no target runtime (QMPC_TARGET_DIR points nowhere).
// Only the documented errors may come out: scenario_error, scalar_name_error, setup_error, and
// exit code 2 with one line on stderr from the program.

#include "app.hpp"

#include <qmpc/numerics/scalar_names.hpp>
#include <qmpc/reports/gate.hpp>
#include <qmpc/verify/check.hpp>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

namespace {

[[noreturn]] void fail(const std::string& what) {
  std::fprintf(stderr, "fuzz_scenario: %s\n", what.c_str());
  std::abort();
}

void scenario_path(const std::string& text) {
  qmpc::scenario sc;
  try {
    sc = qmpc::parse_scenario(text, "fuzz.json");
  } catch (const qmpc::scenario_error& e) {
    const std::string m = e.what();
    if (m.rfind("fuzz.json: ", 0) != 0 || m.find('\n') != std::string::npos)
      fail("a scenario error that is not one line naming the file: " + m);
    return;
  }
  const auto& pb = sc.problem;
  if (pb.control_horizon * pb.model.inputs() > 12 || pb.prediction_horizon > 30) return;
  try {
    (void)qmpc::verify::run_solve(sc, {"f64", "q15.16"});
    qmpc::verify::check_settings settings;
    settings.scalars = {"f32"};
    settings.steps = 1;
    settings.sweep_cap = 20;
    (void)qmpc::verify::run_check(sc, settings);
  } catch (const qmpc::setup_error&) {
  } catch (const qmpc::scenario_error&) {
  }
}

/// Every name the parser accepts runs: its canonical spelling parses back to it, and a
/// controller in it takes a step (or says that the data do not fit).
void scalar_path(const std::string& name) {
  qmpc::scalar_spec spec;
  try {
    spec = qmpc::parse_scalar_name(name);
  } catch (const qmpc::scalar_name_error& e) {
    if (std::string(e.what()).find('\n') != std::string::npos) fail("a multi-line name error");
    return;
  }
  if (qmpc::parse_scalar_name(spec.canonical_name()).canonical_name() != spec.canonical_name())
    fail("a canonical name that does not parse back to itself: " + spec.canonical_name());
  static const qmpc::scenario sc = qmpc::load_scenario(QMPC_FUZZ_SCENARIO);
  static const qmpc::controller_offline off = qmpc::prepare_controller(sc.problem);
  try {
    const auto runner = qmpc::verify::make_runner(spec, off);
    if (runner->info().name != spec.canonical_name())
      fail("a runner that names itself otherwise: " + runner->info().name);
    const qmpc::vector<qmpc::reference> zero = qmpc::vector<qmpc::reference>::Zero(1);
    runner->start(zero, zero, qmpc::vector<qmpc::reference>::Ones(1));
    qmpc::verify::step_record rec;
    runner->step(zero, rec);
    if (rec.u.size() != 1) fail("a step without an input");
  } catch (const qmpc::format_range_error&) { // the data do not fit this format: a finding
  }
}

/// A gate config or baseline is read whole or refused in one line naming the file and the field.
void gate_text_path(const std::string& text) {
  namespace gate = qmpc::reports::gate;
  const auto one_line = [](const gate::gate_error& e) {
    const std::string m = e.what();
    if (m.rfind("fuzz.json: ", 0) != 0 || m.find('\n') != std::string::npos)
      fail("a gate error that is not one line naming the file: " + m);
  };
  try {
    (void)gate::parse_config(text, "fuzz.json");
  } catch (const gate::gate_error& e) {
    one_line(e);
  }
  try {
    const gate::measurement m = gate::parse_baseline(text, "fuzz.json");
    // what was read writes back and reads again as the same
    const std::string again = gate::baseline_text(m);
    if (gate::baseline_text(gate::parse_baseline(again, "fuzz.json")) != again)
      fail("a baseline that does not read back as itself");
  } catch (const gate::gate_error& e) {
    one_line(e);
  }
}

void command_line_path(const std::string& bytes) {
  // cost and recommend stop at the toolchain (a cross build and QEMU take seconds): their
  // arguments and the scenario are still read and refused as usual
  setenv("QMPC_TARGET_DIR", "/nonexistent-qmpc-fuzz/target", 1);
  std::vector<std::string> args = {"qmpc"};
  std::string cur;
  for (const char c : bytes) {
    if (c == '\0') {
      args.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  args.push_back(cur);
  if (args.size() > 12) return;
  bool has_steps = false;
  bool has_out = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "@") args[i] = QMPC_FUZZ_SCENARIO; // the shipped Wang example, read-only
    if (args[i].rfind("--steps", 0) == 0) has_steps = true;
    // never let fuzzed arguments write files: every output goes to an unwritable path
    if (args[i].rfind("--out", 0) == 0) {
      args[i] = args[i].rfind("--output", 0) == 0 ? "--output" : "--out";
      has_out = true;
      if (i + 1 < args.size()) args[i + 1] = "/nonexistent-qmpc-fuzz/out";
    }
    // the gate's files too (its baseline is written with --update-baseline)
    if (args.size() > 1 && args[1] == "gate")
      for (const std::string opt : {"--baseline", "--junit", "--markdown", "--json"})
        if (args[i].rfind(opt, 0) == 0) {
          args[i] = opt;
          if (i + 1 < args.size()) args[i + 1] = "/nonexistent-qmpc-fuzz/out";
        }
    // keep each run short
    if (args[i].rfind("--monte-carlo", 0) == 0) {
      args[i] = "--monte-carlo";
      if (i + 1 < args.size()) args[i + 1] = "2";
    }
  }
  const std::string command = args.size() > 1 ? args[1] : "";
  if ((command == "check" || command == "report") && !has_steps) {
    args.emplace_back("--steps");
    args.emplace_back("1");
  }
  if (command == "report") args.emplace_back("--no-precision-sweep");
  if ((command == "report" || command == "merge") && !has_out) {
    args.emplace_back("--out");
    args.emplace_back("/nonexistent-qmpc-fuzz/out");
  }
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  std::ostringstream out;
  std::ostringstream err;
  const int code = qmpc::cli::run_app(static_cast<int>(argv.size()), argv.data(), out, err);
  const std::string e = err.str();
  if (code != 0 && code != 2 && !(command == "gate" && code == 1))
    fail("exit code " + std::to_string(code));
  if (code == 2 && (e.empty() || e.find('\n') != e.size() - 1))
    fail("an error that is not exactly one line: " + e);
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1 || size > 65536) return 0;
  const std::string rest(reinterpret_cast<const char*>(data + 1), size - 1);
  const int path = data[0] % 8;
  if (path <= 4) {
    scenario_path(rest);
  } else if (path == 5) {
    scalar_path(rest);
  } else if (path == 6) {
    gate_text_path(rest);
  } else {
    command_line_path(rest);
  }
  return 0;
}
