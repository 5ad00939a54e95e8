// `qmpc gate`: it fails on deliberate numerical changes, naming the metric that got worse and
// the input that changed; it passes with no change and says so when a change stays within
// tolerance; requirements hold whatever the baseline says; the baseline reviews well (sorted
// keys, one metric per line, exact numbers, same bytes every run); the JUnit file reads back in
// a real consumer (junitparser); bad input is one line and exit 2.

#include "qmpc_test_paths.hpp"
#include "support/read.hpp"
#include "support/run_app.hpp"
#include "support/test_dir.hpp"

#include <qmpc/reports/gate.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace qmpc::test {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
namespace gate = reports::gate;

json quadcopter() {
  std::ifstream in(std::string(QMPC_SCENARIO_DIR) + "/quadcopter_rate.json");
  return json::parse(in);
}

class Gate : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = fresh_test_dir("gate");
    // 40 closed-loop steps: the step response and its constrained stretch
    config({{"qmpc_gate", 1}, {"steps", 40}});
    scenario(quadcopter());
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  void config(const json& c) const { std::ofstream(path("gate.json")) << c.dump(2); }
  void scenario(const json& s) const { std::ofstream(path("quad.json")) << s.dump(2); }

  /// qmpc gate on quad.json with gate.json and baseline.json, the representations given.
  outcome gate_run(const std::vector<std::string>& scalars, std::vector<std::string> extra = {}) {
    std::vector<std::string> a = {"gate",       path("quad.json"),
                                  "--baseline", path("baseline.json"),
                                  "--config",   path("gate.json")};
    for (const auto& s : scalars) a.insert(a.end(), {"--scalar", s});
    a.insert(a.end(), extra.begin(), extra.end());
    return run_qmpc(a);
  }
  void make_baseline(const std::vector<std::string>& scalars) {
    const outcome o = gate_run(scalars, {"--update-baseline"});
    ASSERT_EQ(o.code, 0) << o.err;
  }
  /// The findings of the last run that wrote --json result.json.
  json findings() const {
    std::ifstream in(path("result.json"));
    return json::parse(in).at("findings");
  }
  std::set<std::string> failing_metrics() const {
    std::set<std::string> out;
    for (const json& f : findings())
      if (f.at("fails").get<bool>()) out.insert(f.at("metric").get<std::string>());
    return out;
  }

  fs::path dir_;
};

const std::vector<std::string> ctrl = {"ctrl=q15.16", "f32"};

std::string join(const std::set<std::string>& s) {
  std::string out;
  for (const auto& x : s) out += x + " ";
  return out;
}

TEST_F(Gate, NoChangePassesAndTheBaselineIsTheSameBytesEveryRun) {
  make_baseline(ctrl);
  const std::string first = read(path("baseline.json"));
  make_baseline(ctrl);
  EXPECT_EQ(read(path("baseline.json")), first);
  const outcome one = gate_run(ctrl, {"--threads", "1", "--json", path("result.json")});
  EXPECT_EQ(one.code, 0) << one.out << one.err;
  EXPECT_EQ(one.out.rfind("qmpc gate: PASS: 0 failing", 0), 0U) << one.out;
  const std::string result_1 = read(path("result.json"));
  const outcome two = gate_run(ctrl, {"--threads", "2", "--json", path("result.json")});
  EXPECT_EQ(two.code, 0);
  EXPECT_EQ(read(path("result.json")), result_1) << "the same bytes whatever the threads";
  for (const json& f : findings()) {
    EXPECT_EQ(f.at("outcome"), "unchanged") << f.dump();
    EXPECT_FALSE(f.at("fails").get<bool>());
  }
}

// Sorted keys, one metric per line, numbers that read back as the measured doubles, no
// timestamps: a diff of two baselines is a list of metrics that moved.
TEST_F(Gate, TheBaselineReviewsWell) {
  make_baseline(ctrl);
  const std::string text = read(path("baseline.json"));
  const json doc = json::parse(text);
  const json& metrics =
      doc.at("scenarios").at("quad").at("representations").at("ctrl").at("metrics");
  EXPECT_EQ(doc["scenarios"]["quad"]["representations"]["ctrl"]["scalar"], "q15.16");
  EXPECT_GE(metrics.size(), 20U);
  std::istringstream lines(text);
  std::string line;
  std::size_t metric_lines = 0;
  const std::regex metric_line(R"re(^ *"([a-z0-9_]+)": ([-+0-9.eE]+|"inf"|"-inf"|"nan"),?$)re");
  while (std::getline(lines, line)) {
    std::smatch m;
    if (std::regex_match(line, m, metric_line) && gate::find_metric(m[1].str()) != nullptr)
      ++metric_lines;
  }
  EXPECT_EQ(metric_lines,
            metrics.size() + doc["scenarios"]["quad"]["representations"]["f32"]["metrics"].size());
  // the text is the canonical form: read and written again it is the same bytes, and within
  // each representation the metrics stand in sorted order
  EXPECT_EQ(gate::baseline_text(gate::parse_baseline(text, "b.json")), text);
  const std::string ctrl_block = text.substr(text.find("\"ctrl\": {"));
  std::size_t last = 0;
  for (const auto& item : metrics.items()) { // nlohmann iterates sorted
    const std::size_t at = ctrl_block.find("\"" + item.key() + "\": ");
    ASSERT_NE(at, std::string::npos) << item.key();
    EXPECT_GT(at, last) << item.key() << " out of order";
    last = at;
  }
  // the numbers are those the engine measures, exactly (not through the gate's own output)
  verify::check_settings cs;
  cs.scalars = {"q15.16"};
  cs.steps = 40;
  const verify::check_report rep = verify::run_check(load_scenario(path("quad.json")), cs);
  const auto engine = gate::metrics_of(rep.representations.at(0), {});
  ASSERT_EQ(engine.size(), metrics.size());
  for (const auto& [name, v] : engine) {
    if (std::isfinite(v)) {
      EXPECT_EQ(metrics.at(name).get<double>(), v) << name;
    } else {
      EXPECT_TRUE(metrics.at(name).is_string()) << name;
    }
  }
  // bits of agreement are those of the divergence
  EXPECT_NEAR(metrics.at("u_divergence_bits").get<double>(),
              std::min(53.0, -std::log2(metrics.at("u_divergence_max").get<double>())), 1e-12);
  EXPECT_EQ(metrics.at("data_fits"), 1);
}

// Truncation biases every product toward -inf: the KKT stationarity residual on the exact QP
// (E dU + F + M' lambda) grows about fivefold on the quadcopter, while the applied u moves by
// only 2% of its divergence, which the 40-sweep budget dominates (measured: 7.47e-4 -> 7.60e-4
// of the u range). The gate names the metric that moved.
TEST_F(Gate, TruncationInsteadOfRoundingFailsNamingTheStationarity) {
  make_baseline(ctrl);
  const outcome o = gate_run({"ctrl=q15.16:floor", "f32"}, {"--json", path("result.json")});
  EXPECT_EQ(o.code, 1) << o.out;
  EXPECT_EQ(failing_metrics(), std::set<std::string>{"kkt_stationarity"});
  EXPECT_NE(o.out.find("inputs of quad changed: representation ctrl: q15.16 -> q15.16:floor"),
            std::string::npos)
      << o.out;
  EXPECT_NE(o.out.find("quad / ctrl / kkt_stationarity: "), std::string::npos) << o.out;
  // f32 did not change
  for (const json& f : findings()) {
    if (f.at("representation") == "f32") {
      EXPECT_EQ(f.at("outcome"), "unchanged") << f.dump();
    }
  }
}

TEST_F(Gate, OneFractionalBitFewerFailsNamingTheDivergence) {
  make_baseline(ctrl);
  const outcome o = gate_run({"ctrl=q16.15", "f32"}, {"--json", path("result.json")});
  EXPECT_EQ(o.code, 1) << o.out;
  const std::set<std::string> failing = failing_metrics();
  EXPECT_EQ(failing.count("u_divergence_max"), 1U) << join(failing);
  EXPECT_EQ(failing.count("u_divergence_bits"), 1U) << join(failing);
}

TEST_F(Gate, FewerSweepsFailNamingTheBudgetAndTheChangedField) {
  make_baseline(ctrl);
  json s = quadcopter();
  s["solver"]["max_sweeps"] = 30;
  scenario(s);
  const outcome o = gate_run(ctrl, {"--json", path("result.json"), "--markdown", path("r.md")});
  EXPECT_EQ(o.code, 1) << o.out;
  // f32 converges on some steps within 40 sweeps and no longer within 30; q15.16 converges on
  // none (its stop test's tolerance rounds to 0), so its budget-hit rate does not move
  EXPECT_NE(o.out.find("quad / f32 / budget_hit_rate: "), std::string::npos) << o.out;
  for (const json& f : findings()) {
    if (f.at("metric") == "budget_hit_rate") {
      EXPECT_EQ(f.at("fails").get<bool>(), f.at("representation") == "f32") << f.dump();
    }
  }
  EXPECT_NE(o.out.find("solver.max_sweeps: 40 -> 30"), std::string::npos) << o.out;
  // Markdown: failures first, then improvements, then the count of what held
  const std::string md = read(path("r.md"));
  EXPECT_EQ(md.rfind("## qmpc gate: FAIL", 0), 0U) << md;
  const auto failures = md.find("### Failures");
  const auto held = md.find("checks held");
  EXPECT_NE(failures, std::string::npos);
  EXPECT_LT(failures, held);
  // fewer sweeps per step is what the sweep metrics see: an improvement, listed after failures
  const auto improvements = md.find("### Improvements");
  ASSERT_NE(improvements, std::string::npos) << md;
  EXPECT_LT(failures, improvements);
  EXPECT_LT(improvements, held);
  EXPECT_NE(md.find("| solver.max\\_sweeps | 40 | 30 |"), std::string::npos) << md;
}

// A constant copied wrongly into the controller: the gain on the roll rate 2% off in every
// representation, while the 50-digit reference keeps the true value.
TEST_F(Gate, APerturbedOfflineMatrixFailsNamingTheDivergence) {
  make_baseline(ctrl);
  config({{"qmpc_gate", 1},
          {"steps", 40},
          {"perturb", {{"matrix", "Kx"}, {"row", 1}, {"col", 1}, {"factor", 1.02}}}});
  const outcome o = gate_run(ctrl, {"--json", path("result.json")});
  EXPECT_EQ(o.code, 1) << o.out;
  const std::set<std::string> failing = failing_metrics();
  EXPECT_EQ(failing.count("u_divergence_max"), 1U) << join(failing);
  for (const json& f : findings())
    if (f.at("metric") == "u_divergence_max") {
      EXPECT_TRUE(f.at("fails").get<bool>()) << f.dump();
    }
  EXPECT_NE(o.out.find("the gate's settings differ from the baseline's: perturb"),
            std::string::npos)
      << o.out;
}

TEST_F(Gate, AChangedWeightFailsAndIsListed) {
  make_baseline(ctrl);
  json s = quadcopter();
  s["weights"]["input_rate"][1] = 0.005;
  scenario(s);
  const outcome o = gate_run(ctrl, {"--json", path("result.json")});
  EXPECT_EQ(o.code, 1) << o.out;
  // a tenfold smaller rate weight on the second input makes E worse conditioned: q15.16's
  // rounded data now move the applied u far from the exact controller's (measured: the largest
  // divergence 7.5e-4 -> 4.0e-2) and its verdict falls. A rounding-level change would be noise:
  // f32's stationarity residual moves by half either way with the order of its sums.
  const std::set<std::string> failing = failing_metrics();
  for (const char* m : {"verdict", "u_divergence_max", "y_divergence_max"})
    EXPECT_EQ(failing.count(m), 1U) << m << " in " << join(failing);
  EXPECT_NE(o.out.find("quad / ctrl / u_divergence_max: "), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("weights.input_rate[1]: 0.05 -> 0.005"), std::string::npos) << o.out;
  // every failing metric really moved by more than its tolerance
  for (const json& f : findings()) {
    if (!f.at("fails").get<bool>() || !f.at("baseline").is_number() || !f.at("now").is_number())
      continue;
    const double b = f.at("baseline").get<double>();
    const double n = f.at("now").get<double>();
    const double allowed = std::max(f.at("tolerance").at("absolute").get<double>(),
                                    f.at("tolerance").at("relative").get<double>() * std::fabs(b));
    EXPECT_GT(std::fabs(n - b), allowed) << f.dump();
  }
}

TEST_F(Gate, AChangeWithinTolerancePassesAndSaysSo) {
  make_baseline(ctrl);
  json s = quadcopter();
  s["weights"]["input_rate"][0] = 0.05 * (1 + 1e-9);
  scenario(s);
  const outcome o = gate_run(ctrl, {"--json", path("result.json")});
  EXPECT_EQ(o.code, 0) << o.out;
  std::size_t within = 0;
  for (const json& f : findings()) within += f.at("outcome") == "within tolerance" ? 1U : 0U;
  EXPECT_GT(within, 0U);
  EXPECT_NE(o.out.find("within tolerance:\n"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("weights.input_rate[0]"), std::string::npos) << o.out;
}

TEST_F(Gate, RequirementsHoldWhateverTheBaselineSays) {
  config({{"qmpc_gate", 1},
          {"steps", 40},
          {"requirements",
           {{{"metric", "events_saturations"}, {"at_most", 0}},
            {{"representation", "ctrl"}, {"metric", "u_divergence_max"}, {"at_most", 1e-9}}}}});
  make_baseline(ctrl);
  const outcome o = gate_run(ctrl, {"--json", path("result.json")});
  EXPECT_EQ(o.code, 1) << o.out;
  std::size_t met = 0, broken = 0;
  for (const json& f : findings()) {
    if (f.at("outcome") == "requirement met") ++met;
    if (f.at("outcome") == "requirement broken") {
      ++broken;
      EXPECT_EQ(f.at("metric"), "u_divergence_max");
      EXPECT_EQ(f.at("representation"), "ctrl");
    }
  }
  EXPECT_EQ(met, 2U); // no saturation in either representation
  EXPECT_EQ(broken, 1U);
  EXPECT_NE(o.out.find("quad / ctrl / u_divergence_max: "), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("required at most 1e-09: requirement broken"), std::string::npos) << o.out;
}

// A requirement that matches no representation, or whose metric this run does not measure,
// fails: it would otherwise loosen the gate unseen.
TEST_F(Gate, ARequirementThatCannotBeCheckedFails) {
  config({{"qmpc_gate", 1},
          {"steps", 40},
          {"requirements",
           {{{"representation", "q15.16"}, {"metric", "events_saturations"}, {"at_most", 0}},
            {{"representation", "ctrl"}, {"metric", "mc_u_divergence_max"}, {"at_most", 1}}}}});
  make_baseline(ctrl);
  const outcome o = gate_run(ctrl, {"--json", path("result.json")});
  EXPECT_EQ(o.code, 1) << o.out;
  EXPECT_NE(o.out.find("requirements[0] (events_saturations at most 0, scenario *, representation "
                       "q15.16) matches no scenario and representation of this run"),
            std::string::npos)
      << o.out;
  EXPECT_NE(o.out.find("quad / ctrl / mc_u_divergence_max: not measured (no Monte Carlo in this "
                       "run), required at most 1: requirement broken"),
            std::string::npos)
      << o.out;
}

TEST_F(Gate, WhatIsOnOneSideOnlyFailsUnlessAllowed) {
  make_baseline(ctrl);
  outcome o = gate_run({"ctrl=q15.16"}, {"--json", path("result.json")});
  EXPECT_EQ(o.code, 1) << o.out;
  EXPECT_NE(o.out.find("quad / f32: the representation is in the baseline but not in this run"),
            std::string::npos)
      << o.out;
  o = gate_run({"ctrl=q15.16", "f32", "f64"});
  EXPECT_EQ(o.code, 1) << o.out;
  EXPECT_NE(o.out.find("quad / f64: the representation is in this run but not in the baseline"),
            std::string::npos)
      << o.out;
  // a scenario on one side only
  std::ofstream(path("other.json")) << quadcopter().dump();
  o = run_qmpc({"gate", path("quad.json"), path("other.json"), "--baseline", path("baseline.json"),
                "--config", path("gate.json"), "--scalar", "ctrl=q15.16", "--scalar", "f32"});
  EXPECT_EQ(o.code, 1) << o.out;
  EXPECT_NE(o.out.find("other: the scenario is in this run but not in the baseline"),
            std::string::npos)
      << o.out;
  o = run_qmpc({"gate", path("other.json"), "--baseline", path("baseline.json"), "--config",
                path("gate.json"), "--scalar", "ctrl=q15.16", "--scalar", "f32"});
  EXPECT_EQ(o.code, 1) << o.out;
  EXPECT_NE(o.out.find("quad: the scenario is in the baseline but not in this run"),
            std::string::npos)
      << o.out;
  config({{"qmpc_gate", 1}, {"steps", 40}, {"allow_missing", true}, {"allow_new", true}});
  o = gate_run({"ctrl=q15.16", "f64"});
  EXPECT_EQ(o.code, 0) << o.out;
  EXPECT_NE(o.out.find("(allowed)"), std::string::npos) << o.out;
}

TEST_F(Gate, ADifferentBuildIsAWarningNeverASilentPass) {
  make_baseline(ctrl);
  json b = json::parse(read(path("baseline.json")));
  b["environment"]["compiler"] = "gcc 1.0.0";
  b["environment"]["fp_contract"] = "fast";
  std::ofstream(path("baseline.json")) << b.dump(2);
  const outcome o = gate_run(ctrl);
  EXPECT_EQ(o.code, 0) << o.out;
  EXPECT_NE(
      o.out.find("warning: the baseline was made with the compiler gcc 1.0.0, this run with "),
      std::string::npos)
      << o.out;
  EXPECT_NE(o.out.find("warning: the baseline was made with -ffp-contract fast, this run with "),
            std::string::npos)
      << o.out;
}

TEST_F(Gate, JUnitReadsBackInJunitparser) {
  make_baseline(ctrl);
  json s = quadcopter();
  s["solver"]["max_sweeps"] = 30;
  scenario(s);
  const outcome o = gate_run(ctrl, {"--junit", path("gate.xml"), "--json", path("result.json")});
  ASSERT_EQ(o.code, 1);
  std::size_t cases = 0, failures = 0;
  for (const json& f : findings()) {
    ++cases;
    failures += f.at("fails").get<bool>() ? 1U : 0U;
  }
  // a real consumer: Debian's python3-junitparser
  const std::string script = path("read.py");
  std::ofstream(script) << "import sys\n"
                           "from junitparser import JUnitXml, Failure\n"
                           "xml = JUnitXml.fromfile(sys.argv[1])\n"
                           "suites = list(xml)\n"
                           "cases = [c for s in suites for c in s]\n"
                           "failed = [c for c in cases if any(isinstance(r, Failure) for r in "
                           "c.result)]\n"
                           "print(len(suites), len(cases), len(failed))\n"
                           "for c in failed: print(c.classname, '|', c.name, '|', "
                           "c.result[0].message)\n";
  const std::string cmd = "/usr/bin/python3 " + script + " " + path("gate.xml");
  FILE* p = popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string got;
  char buf[4096];
  std::size_t n = 0;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) got.append(buf, n);
  ASSERT_EQ(pclose(p), 0) << got;
  EXPECT_EQ(got.substr(0, got.find('\n')), fmt::format("1 {} {}", cases, failures)) << got;
  EXPECT_NE(got.find("qmpc.gate.quad | f32 / budget_hit_rate | quad / f32 / budget_hit_rate: "),
            std::string::npos)
      << got;
}

TEST_F(Gate, MonteCarloWorstCasesWhenTheConfigAsks) {
  config({{"qmpc_gate", 1}, {"steps", 20}});
  make_baseline({"ctrl=q15.16"});
  const json plain = json::parse(read(path("baseline.json")));
  for (const auto& item : plain["scenarios"]["quad"]["representations"]["ctrl"]["metrics"].items())
    EXPECT_NE(item.key().rfind("mc_", 0), 0U) << "no Monte Carlo asked for: " << item.key();
  config({{"qmpc_gate", 1}, {"steps", 20}, {"monte_carlo", {{"samples", 3}, {"seed", 7}}}});
  // the baseline has no mc_ metrics: each is new, and fails
  const outcome fresh = gate_run({"ctrl=q15.16"});
  EXPECT_EQ(fresh.code, 1);
  EXPECT_NE(fresh.out.find("quad / ctrl / mc_u_divergence_max: the metric is in this run but not "
                           "in the baseline"),
            std::string::npos)
      << fresh.out;
  make_baseline({"ctrl=q15.16"});
  const json b = json::parse(read(path("baseline.json")));
  const json& m = b["scenarios"]["quad"]["representations"]["ctrl"]["metrics"];
  for (const char* k : {"mc_u_divergence_max", "mc_du_violation_max", "mc_budget_hit_rate",
                        "mc_verdict_worst", "mc_fail_samples"})
    EXPECT_TRUE(m.contains(k)) << k;
  // the worst case over the samples is at least as bad as each sample's: recomputed here
  verify::check_settings cs;
  cs.scalars = {"q15.16"};
  cs.steps = 20;
  const qmpc::scenario sc = load_scenario(path("quad.json"));
  double worst = 0;
  double fails = 0;
  for (std::uint64_t i = 0; i < 3; ++i) {
    const auto r = verify::run_check(draw_from_envelope(sc, 7, i), cs).representations.at(0);
    worst = std::max(worst, r.loop_u.relative);
    fails += r.result == verify::verdict::fail ? 1 : 0;
  }
  EXPECT_EQ(m.at("mc_u_divergence_max").get<double>(), worst);
  EXPECT_EQ(m.at("mc_fail_samples").get<double>(), fails);
  EXPECT_EQ(b["settings"]["monte_carlo"], 3);
  const outcome o = gate_run({"ctrl=q15.16"});
  EXPECT_EQ(o.code, 0) << o.out;
  // another seed is another run: said as a warning, and compared
  config({{"qmpc_gate", 1}, {"steps", 20}, {"monte_carlo", {{"samples", 3}, {"seed", 8}}}});
  const outcome other = gate_run({"ctrl=q15.16"});
  EXPECT_NE(other.out.find("the gate's settings differ from the baseline's: seed: 7 -> 8"),
            std::string::npos)
      << other.out;
  EXPECT_TRUE(other.code == 0 || other.code == 1) << other.err;
  // other samples, so the Monte-Carlo metrics moved and were compared
  EXPECT_NE(other.out.find("quad / ctrl / mc_u_divergence_max: "), std::string::npos) << other.out;
  // and without Monte Carlo, the baseline's mc_ metrics are missing
  config({{"qmpc_gate", 1}, {"steps", 20}});
  const outcome without = gate_run({"ctrl=q15.16"});
  EXPECT_EQ(without.code, 1);
  EXPECT_NE(without.out.find("quad / ctrl / mc_u_divergence_max: the metric is in the baseline but "
                             "not in this run"),
            std::string::npos)
      << without.out;
}

TEST_F(Gate, BadInputIsOneLineAndExit2) {
  const auto refused = [&](const std::vector<std::string>& scalars, const std::string& what) {
    const outcome o = gate_run(scalars);
    EXPECT_EQ(o.code, 2) << what << ": " << o.out;
    EXPECT_EQ(o.err.find('\n'), o.err.size() - 1) << o.err;
    EXPECT_NE(o.err.find(what), std::string::npos) << "expected '" << what << "' in " << o.err;
  };
  refused(ctrl, path("baseline.json") + ": (baseline): expected a baseline file, found none");
  make_baseline(ctrl);
  config({{"qmpc_gate", 1}, {"tolerance", {}}});
  refused(ctrl, path("gate.json") + ": tolerance: expected one of the keys");
  config({{"qmpc_gate", 1}, {"tolerances", {{{"metric", "u_divergance_max"}, {"relative", 1}}}}});
  refused(ctrl, path("gate.json") + ": tolerances[0].metric: expected a metric or a kind");
  config({{"qmpc_gate", 2}});
  refused(ctrl, path("gate.json") + ": qmpc_gate: expected 1");
  config({{"qmpc_gate", 1}, {"requirements", {{{"metric", "verdict"}}}}});
  refused(ctrl, path("gate.json") + ": requirements[0]: expected at_most or at_least");
  // a number beyond double's range is refused like a syntax error (found by fuzz_scenario)
  std::ofstream(path("gate.json")) << R"({"qmpc_gate": 1, "steps": 1e400})";
  refused(ctrl, path("gate.json") + ": (document): expected a JSON gate config");
  std::ofstream(path("gate.json")) << R"({"qmpc_gate": 1, "steps": 2, "steps": 3})";
  refused(ctrl, path("gate.json") + ": steps: expected the key once");
  config({{"qmpc_gate", 1}});
  refused({"ctrl=q15.99"}, "--scalar: ");
  refused({"a=f32", "a=f64"}, "expected each label once");
  json b = json::parse(read(path("baseline.json")));
  b["scenarios"]["quad"]["representations"]["ctrl"]["metrics"]["verdict"] = "bad";
  std::ofstream(path("baseline.json")) << b.dump(2);
  refused(ctrl, path("baseline.json") +
                    ": scenarios.quad.representations.ctrl.metrics.verdict: expected a number");
  {
    std::string text = b.dump(2);
    text.insert(text.find('{') + 1, "\"settings\": {},");
    std::ofstream(path("baseline.json")) << text;
  }
  refused(ctrl, path("baseline.json") + ": settings: expected the key once");
  std::ofstream(path("baseline.json")) << "{";
  refused(ctrl, path("baseline.json") + ": (document): expected a qmpc gate baseline");
  std::ofstream(path("baseline.json")) << R"({"schema": "qmpc-gate-baseline", "x": -1e400})";
  refused(ctrl, path("baseline.json") + ": (document): expected a qmpc gate baseline");
  // --update-baseline over a broken baseline, with a broken scenario: only the error is said
  // (the baseline stays as it was)
  std::ofstream(path("bad.json")) << "{";
  const outcome update = run_qmpc({"gate", path("bad.json"), "--baseline", path("baseline.json"),
                                   "--config", path("gate.json"), "--update-baseline"});
  EXPECT_EQ(update.code, 2);
  EXPECT_EQ(update.err.find('\n'), update.err.size() - 1) << update.err;
  EXPECT_EQ(update.err.find("it is replaced"), std::string::npos) << update.err;
  EXPECT_EQ(read(path("baseline.json")), R"({"schema": "qmpc-gate-baseline", "x": -1e400})");
}

// Every output is refused before any is written: a later one that cannot be written leaves an
// earlier one as it was (and no work is done).
TEST_F(Gate, AnOutputThatCannotBeWrittenLeavesTheOthersAsTheyWere) {
  make_baseline(ctrl);
  std::ofstream(path("keep.xml")) << "keep";
  for (const std::vector<std::string>& later :
       {std::vector<std::string>{"--markdown", dir_.string()},
        std::vector<std::string>{"--json", path("missing/result.json")}}) {
    std::vector<std::string> extra = {"--junit", path("keep.xml")};
    extra.insert(extra.end(), later.begin(), later.end());
    const outcome o = gate_run(ctrl, extra);
    EXPECT_EQ(o.code, 2) << later[0];
    EXPECT_EQ(o.err.find('\n'), o.err.size() - 1) << o.err;
    EXPECT_NE(o.err.find("(output): expected"), std::string::npos) << o.err;
    EXPECT_EQ(read(path("keep.xml")), "keep") << later[0];
  }
}

// The metrics come from the engine's check, value for value.
TEST(GateMetrics, AreTheEnginesNumbers) {
  verify::check_settings s;
  s.scalars = {"q15.16"};
  s.steps = 30;
  const verify::check_report rep =
      verify::run_check(load_scenario(std::string(QMPC_SCENARIO_DIR) + "/quadcopter_rate.json"), s);
  const verify::representation_check& r = rep.representations.at(0);
  const auto m = gate::metrics_of(r, {});
  EXPECT_EQ(m.at("u_divergence_max"), r.loop_u.relative);
  EXPECT_EQ(m.at("u_divergence_bits"), r.loop_u.bits);
  EXPECT_LE(m.at("u_divergence_p99"), m.at("u_divergence_max"));
  EXPECT_EQ(m.at("budget_hit_rate"), static_cast<double>(r.budget_hits) / 30.0);
  EXPECT_EQ(m.at("sweeps_max"), r.sweeps.max);
  EXPECT_EQ(m.at("kkt_primal"), r.worst_kkt.primal_violation);
  EXPECT_EQ(m.at("du_violation_max"), r.worst_du.fraction);
  EXPECT_EQ(m.at("verdict"), static_cast<double>(r.result));
  // p99 over 30 steps is the largest step's divergence (nearest rank: ceil(0.99 * 30) = 30)
  EXPECT_EQ(m.at("u_divergence_p99"), m.at("u_divergence_max"));
  // every metric but the Monte-Carlo and target ones (those need samples or a target)
  for (const auto& info : gate::metrics())
    if (info.name.substr(0, 3) != "mc_" && info.name.substr(0, 7) != "target_") {
      EXPECT_EQ(m.count(std::string(info.name)), 1U) << info.name;
    }
}

// Tolerances: defaults per kind and family, then the config's rules in order.
TEST(GateTolerance, DefaultsThenRulesInOrder) {
  EXPECT_EQ(gate::family_of("q7.24"), gate::family::fixed_point);
  EXPECT_EQ(gate::family_of("bf16"), gate::family::half_precision);
  const gate::tolerance t =
      gate::default_tolerance(gate::metric_kind::divergence, gate::family::double_precision);
  EXPECT_EQ(t.allowed(1.0), 0.10);
  EXPECT_EQ(t.allowed(0.0), 1e-12);
  const gate::config c = gate::parse_config(
      R"({"qmpc_gate": 1, "tolerances": [{"metric": "divergence", "relative": 0.5},
          {"scenario": "quad", "representation": "ctrl", "metric": "u_divergence_max",
           "absolute": 0.25}]})",
      "c.json");
  ASSERT_EQ(c.tolerances.size(), 2U);
  gate::measurement base, now;
  gate::measured_representation r{"ctrl", "q15.16", {{"u_divergence_max", 1.0}}};
  base.scenarios.push_back({"quad", "quad.json", "q", nullptr, {r}, {}});
  r.metrics["u_divergence_max"] = 1.4; // within 50%
  now.scenarios.push_back({"quad", "quad.json", "q", nullptr, {r}, {}});
  gate::result res = gate::compare(base, now, c);
  ASSERT_EQ(res.findings.size(), 1U);
  EXPECT_EQ(res.findings[0].what, gate::outcome::within_tolerance);
  EXPECT_EQ(res.findings[0].tol.absolute, 0.25);
  EXPECT_EQ(res.findings[0].tol.relative, 0.5);
  now.scenarios[0].representations[0].metrics["u_divergence_max"] = 1.6;
  res = gate::compare(base, now, c);
  EXPECT_EQ(res.findings[0].what, gate::outcome::regressed);
  now.scenarios[0].representations[0].metrics["u_divergence_max"] = 0.4;
  res = gate::compare(base, now, c);
  EXPECT_EQ(res.findings[0].what, gate::outcome::improved);
  EXPECT_TRUE(res.passed());
  // the message: the change in whole percent, or in three significant digits beyond 9999%
  EXPECT_EQ(res.findings[0].message,
            "quad / ctrl / u_divergence_max: 1 -> 0.4 (better by 0.6, -60%), tolerance 50% or "
            "0.25: improved");
  now.scenarios[0].representations[0].metrics["u_divergence_max"] = 40248.036;
  res = gate::compare(base, now, c);
  EXPECT_NE(res.findings[0].message.find("(worse by 4.02e+04, +4.02e+06%)"), std::string::npos)
      << res.findings[0].message;
  for (const auto& [now_value, text] : std::vector<std::pair<double, std::string>>{
           {100.994, "+9999%)"}, {100.995, "+1e+04%)"}, {-199, "-2e+04%)"}}) {
    now.scenarios[0].representations[0].metrics["u_divergence_max"] = now_value;
    res = gate::compare(base, now, c);
    EXPECT_NE(res.findings[0].message.find(text), std::string::npos) << res.findings[0].message;
  }
  // not finite is the worst there is, infinity included
  now.scenarios[0].representations[0].metrics["u_divergence_max"] =
      std::numeric_limits<double>::quiet_NaN();
  res = gate::compare(base, now, c);
  EXPECT_EQ(res.findings[0].what, gate::outcome::regressed);
  base.scenarios[0].representations[0].metrics["u_divergence_max"] =
      std::numeric_limits<double>::infinity();
  res = gate::compare(base, now, c);
  EXPECT_EQ(res.findings[0].what, gate::outcome::regressed) << "inf -> nan";
  // later rules win: a third rule sets the relative tolerance again
  const gate::config c3 = gate::parse_config(
      R"({"qmpc_gate": 1, "tolerances": [{"metric": "divergence", "relative": 0.5},
          {"metric": "u_divergence_max", "absolute": 0.25}, {"metric": "divergence",
           "relative": 0.3}]})",
      "c.json");
  base.scenarios[0].representations[0].metrics["u_divergence_max"] = 1.0;
  now.scenarios[0].representations[0].metrics["u_divergence_max"] = 1.4;
  res = gate::compare(base, now, c3);
  EXPECT_EQ(res.findings[0].tol.relative, 0.3);
  EXPECT_EQ(res.findings[0].tol.absolute, 0.25);
  EXPECT_EQ(res.findings[0].what, gate::outcome::regressed);
  // a metric's name matches that metric only: "verdict" does not loosen mc_verdict_worst
  const gate::config cv = gate::parse_config(
      R"({"qmpc_gate": 1, "tolerances": [{"metric": "verdict", "absolute": 5}]})", "c.json");
  gate::measurement vb, vn;
  gate::measured_representation v{"ctrl", "q15.16", {{"verdict", 0}, {"mc_verdict_worst", 0}}};
  vb.scenarios.push_back({"quad", "quad.json", "q", nullptr, {v}, {}});
  v.metrics = {{"verdict", 2}, {"mc_verdict_worst", 2}};
  vn.scenarios.push_back({"quad", "quad.json", "q", nullptr, {v}, {}});
  res = gate::compare(vb, vn, cv);
  ASSERT_EQ(res.findings.size(), 2U);
  for (const auto& f : res.findings)
    EXPECT_EQ(f.what,
              f.metric == "verdict" ? gate::outcome::within_tolerance : gate::outcome::regressed)
        << f.metric;
}

TEST(GateInputs, DiffNamesEachChangedField) {
  const json a = json::parse(R"({"solver": {"max_sweeps": 40}, "w": [0.05, 0.05], "x": 1})");
  const json b = json::parse(R"({"solver": {"max_sweeps": 30}, "w": [0.05, 0.02], "y": 2})");
  const auto d = gate::diff_inputs(a, b);
  ASSERT_EQ(d.size(), 4U);
  EXPECT_EQ(d[0].field, "solver.max_sweeps");
  EXPECT_EQ(d[0].before, "40");
  EXPECT_EQ(d[0].after, "30");
  EXPECT_EQ(d[1].field, "w[1]");
  EXPECT_EQ(d[2].field, "x");
  EXPECT_EQ(d[2].after, "(absent)");
  EXPECT_EQ(d[3].field, "y");
}

} // namespace
} // namespace qmpc::test
