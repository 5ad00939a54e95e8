// `qmpc report` and `qmpc merge`: the content against the check engine, determinism, shards
// merged byte for byte, escaping of input text, envelopes, and the report directory never left
// half-written.

#include "qmpc_test_paths.hpp"
#include "support/read.hpp"
#include "support/run_app.hpp"
#include "support/test_dir.hpp"

#include <qmpc/reports/report.hpp>
#include <qmpc/reports/text.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace qmpc::test {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

outcome run(std::vector<std::string> args) { return run_qmpc(std::move(args)); }

/// The constrained double integrator with an envelope and a short run: small enough for the
/// sanitizer build.
json small_scenario() {
  std::ifstream in(std::string(QMPC_SCENARIO_DIR) + "/double_integrator_constrained.json");
  json j = json::parse(in);
  j["simulation"]["steps"] = 12;
  j["envelope"] = {{"state", {{"min", {-0.5, -0.2}}, {"max", {0.5, 0.2}}}},
                   {"reference", {{"min", {-1.0}}, {"max", {1.0}}}}};
  return j;
}

class Report : public ::testing::Test {
protected:
  void SetUp() override { dir_ = fresh_test_dir("report"); }
  void TearDown() override { fs::remove_all(dir_); }
  std::string file(const std::string& name, const json& j) const {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << j.dump(2);
    return p.string();
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  /// Leaves no temporary directory or file beside the outputs.
  void expect_no_temporaries() const {
    for (const auto& e : fs::directory_iterator(dir_))
      EXPECT_EQ(e.path().filename().string().rfind(".qmpc-", 0), std::string::npos)
          << "left behind: " << e.path();
  }
  fs::path dir_;
};

const std::vector<std::string> quick = {"--scalar", "f64",    "--scalar",  "f32",
                                        "--scalar", "q15.16", "--threads", "2"};

std::vector<std::string> args(std::vector<std::string> head,
                              const std::vector<std::string>& tail = quick) {
  head.insert(head.end(), tail.begin(), tail.end());
  return head;
}

TEST_F(Report, WritesEveryFileAndTheContentIsTheCheckEngines) {
  const std::string sc = file("s.json", small_scenario());
  const outcome o = run(args({"report", sc, "--monte-carlo", "3", "--out", path("r")}));
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_EQ(o.out, "qmpc: wrote " + path("r") + "\n");
  EXPECT_EQ(o.err, ""); // not a terminal: no progress bar
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(path("r"))) names.insert(e.path().filename());
  EXPECT_EQ(names, (std::set<std::string>{"index.html", "report.md", "report.json",
                                          "scenario-1-trajectories.csv", "scenario-1-steps.csv",
                                          "scenario-1-precision-sweep.csv",
                                          "scenario-1-monte-carlo.csv"}));
  const json rep = json::parse(read(dir_ / "r" / "report.json"));
  EXPECT_EQ(rep.at("schema"), "qmpc-report");
  EXPECT_EQ(rep.at("schema_version"), reports::report_schema_version);
  const json& s = rep.at("scenarios").at(0);

  // the nominal section is exactly what the check engine says for the same settings, plus each
  // range certificate of a Q format, f32 or f64 (proofs_test.cpp checks those fields)
  verify::check_settings cs;
  cs.scalars = {"f64", "f32", "q15.16"};
  const json direct = json::parse(verify::to_json(verify::run_check(load_scenario(sc), cs)).dump());
  json nominal = s.at("nominal");
  for (json& r : nominal.at("representations")) {
    EXPECT_TRUE(r.contains("certificate"));
    r.erase("certificate");
    for (json& q : r.at("ranges")) {
      q.erase("certified_max_abs");
      q.erase("observed_in_envelope_max_abs");
    }
  }
  EXPECT_EQ(nominal, direct);

  // the precision sweep: every split of a 32-bit word, F increasing from 0 to 31, each row the
  // check's verdict
  const json& sweep = s.at("precision_sweep");
  ASSERT_EQ(sweep.size(), 32U);
  EXPECT_EQ(sweep[0].at("fraction_bits"), 0);
  for (std::size_t i = 1; i < sweep.size(); ++i) {
    EXPECT_GT(sweep[i].at("fraction_bits"), sweep[i - 1].at("fraction_bits"));
    EXPECT_EQ(sweep[i].at("word_bits"), 32);
  }
  verify::check_settings one;
  one.scalars = {"q19.12"};
  const verify::check_report q12 = verify::run_check(load_scenario(sc), one);
  EXPECT_EQ(sweep[12].at("scalar"), "q19.12");
  EXPECT_EQ(sweep[12].at("verdict"), to_string(q12.representations[0].result));
  EXPECT_EQ(sweep[12].at("closed_loop_divergence_u").at("absolute").get<double>(),
            q12.representations[0].loop_u.absolute);

  // Monte Carlo: three samples drawn inside the envelope, tallied per representation
  const json& mc = s.at("monte_carlo");
  ASSERT_EQ(mc.at("per_sample").size(), 3U);
  for (const json& smp : mc.at("per_sample")) {
    EXPECT_LE(std::fabs(smp.at("xm")[0].get<double>()), 0.5);
    EXPECT_LE(std::fabs(smp.at("reference")[0].get<double>()), 1.0);
  }
  for (const json& sum : mc.at("summary"))
    EXPECT_EQ(sum.at("pass").get<int>() + sum.at("warn").get<int>() + sum.at("fail").get<int>(), 3);

  // the Markdown: one summary row per representation, and the rules in the engine's words
  // (verdict.cpp says them once; the check's text and the report print them from there)
  const std::string md = read(dir_ / "r" / "report.md");
  for (const char* name : {"| f64 |", "| f32 |", "| q15.16 |"})
    EXPECT_NE(md.find(name), std::string::npos) << name;
  const std::string rules = verify::describe_verdicts(verify::verdict_thresholds{});
  EXPECT_NE(rules.find("when the applied u departs from the 50-digit loop by more than 1% "
                       "of the u range"),
            std::string::npos)
      << rules;
  EXPECT_NE(md.find("Verdicts: " + reports::markdown_escape(rules) + "."), std::string::npos);
  EXPECT_NE(reports::to_text(verify::run_check(load_scenario(sc), cs)).find("verdicts: " + rules),
            std::string::npos);
  EXPECT_NE(md.find("(index.html)"), std::string::npos);
  // the plots are drawn in index.html and named in the Markdown, under their heading
  const auto plots = md.find("### Closed loop (measured)\n\n- ");
  EXPECT_NE(plots, std::string::npos) << md;
  EXPECT_NE(md.find("(plotted in index.html)\n", plots), std::string::npos) << md;

  // the CSV reads back as the JSON's numbers
  std::istringstream csv(read(dir_ / "r" / "scenario-1-trajectories.csv"));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "representation,k,t,y1,u1,du1");
  std::vector<std::string> rows;
  while (std::getline(csv, line)) rows.push_back(line);
  const std::size_t steps = s.at("nominal").at("reference").at("y").size();
  EXPECT_EQ(rows.size(), steps * 4); // the reference loop and three representations
  const json& last = s.at("nominal").at("representations").at(2).at("per_step").back();
  std::istringstream fields(rows.back());
  std::vector<std::string> f;
  for (std::string x; std::getline(fields, x, ',');) f.push_back(x);
  ASSERT_EQ(f.size(), 6U);
  EXPECT_EQ(f[0], "q15.16");
  EXPECT_EQ(std::stod(f[4]), last.at("u")[0].get<double>());
  expect_no_temporaries();
}

// --sweep-word 16: the sweep covers every split of a 16-bit word, q15.0 to q0.15, in the JSON
// and in its CSV file, each row the check's verdict for that format (two checked on their own).
TEST_F(Report, TheSixteenBitSweepCoversEverySplitOfTheWord) {
  const std::string sc = file("s.json", small_scenario());
  const outcome o = run(args({"report", sc, "--sweep-word", "16", "--out", path("r")}));
  ASSERT_EQ(o.code, 0) << o.err;
  const json rep = json::parse(read(dir_ / "r" / "report.json"));
  const json& sweep = rep.at("scenarios").at(0).at("precision_sweep");
  ASSERT_EQ(sweep.size(), 16U);
  for (std::size_t f = 0; f < sweep.size(); ++f) {
    EXPECT_EQ(sweep[f].at("scalar"), "q" + std::to_string(15 - f) + "." + std::to_string(f));
    EXPECT_EQ(sweep[f].at("fraction_bits"), static_cast<int>(f));
    EXPECT_EQ(sweep[f].at("word_bits"), 16);
  }
  // q13.2 holds this controller's data (q12.3 and narrower do not: 1 / T_ii needs 13 integer
  // bits), so its row has a closed loop; q7.8's is the refusal
  for (const char* name : {"q13.2", "q7.8"}) {
    verify::check_settings one;
    one.scalars = {name};
    const verify::check_report rep1 = verify::run_check(load_scenario(sc), one);
    const verify::representation_check& r = rep1.representations.at(0);
    ASSERT_EQ(r.unfit.has_value(), std::string(name) == "q7.8") << name;
    const json& row = sweep[std::string(name) == "q13.2" ? 2 : 8];
    EXPECT_EQ(row.at("verdict"), to_string(r.result)) << name;
    EXPECT_EQ(row.at("closed_loop_divergence_u").at("absolute").is_null(), r.unfit.has_value())
        << name;
    if (!r.unfit) {
      EXPECT_EQ(row.at("closed_loop_divergence_u").at("absolute").get<double>(), r.loop_u.absolute);
    }
  }
  // the CSV: a header and one line per split, in the same order
  std::istringstream csv(read(dir_ / "r" / "scenario-1-precision-sweep.csv"));
  std::vector<std::string> lines;
  for (std::string line; std::getline(csv, line);) lines.push_back(line);
  ASSERT_EQ(lines.size(), 17U);
  for (std::size_t f = 0; f < 16; ++f) {
    const std::string name = "q" + std::to_string(15 - f) + "." + std::to_string(f);
    EXPECT_EQ(lines[f + 1].rfind(name + ",", 0), 0U) << lines[f + 1];
  }
}

// report --remedies: each scenario's remedies side by side, as check --remedies computes them
// (the seed's row is the nominal run's own figures), in report.json and as a table.
// A refuted certificate's bounds assumed that nothing overflowed before them: the Ranges table
// says so instead of calling them certified (the quadcopter's stop test saturates q7.24 at a
// corner of its envelope; q15.16 is proven).
TEST_F(Report, BoundsOfARefutedCertificateAreNotCalledCertified) {
  const std::string sc = std::string(QMPC_SCENARIO_DIR) + "/quadcopter_rate.json";
  const outcome o = run({"report", sc, "--steps", "5", "--monte-carlo", "0", "--no-precision-sweep",
                         "--scalar", "q7.24", "--scalar", "q15.16", "--out", path("r")});
  ASSERT_EQ(o.code, 0) << o.err;
  const std::string md = read(dir_ / "r" / "report.md");
  EXPECT_NE(md.find("Range certificate of q7.24 over the envelope: refuted"), std::string::npos);
  std::istringstream lines(md);
  int q7 = 0, q15 = 0;
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("| q7.24 | lambda |", 0) == 0) {
      ++q7;
      EXPECT_NE(line.find("only if nothing overflows before it (certificate refuted)"),
                std::string::npos)
          << line;
    }
    if (line.rfind("| q15.16 | lambda |", 0) == 0) {
      ++q15;
      EXPECT_EQ(line.find("only if"), std::string::npos) << line;
      EXPECT_NE(line.find("x the worst seen in the envelope"), std::string::npos) << line;
    }
  }
  EXPECT_EQ(q7, 1);
  EXPECT_EQ(q15, 1);
}

TEST_F(Report, RemediesAreComparedWhenAsked) {
  const std::string sc = file("s.json", small_scenario());
  const std::vector<std::string> tail = {"--scalar", "f64", "--no-precision-sweep"};
  ASSERT_EQ(run(args({"report", sc, "--out", path("plain")}, tail)).code, 0);
  const json plain = json::parse(read(dir_ / "plain" / "report.json"));
  EXPECT_FALSE(plain.at("scenarios").at(0).contains("remedies"));
  const outcome o = run(args({"report", sc, "--remedies", "--out", path("r")}, tail));
  ASSERT_EQ(o.code, 0) << o.err;
  const json rep = json::parse(read(dir_ / "r" / "report.json"));
  const json& s = rep.at("scenarios").at(0);
  const json& rem = s.at("remedies");
  ASSERT_EQ(rem.size(), verify::default_remedies(load_scenario(sc)).size());
  EXPECT_EQ(rem[0].at("setting"), "seed");
  const json& seed = rem[0].at("representations").at(0);
  const json& nominal = s.at("nominal").at("representations").at(0);
  EXPECT_EQ(seed.at("worst_du_violation_fraction"),
            nominal.at("worst_du_violation").at("fraction_of_limit"));
  EXPECT_EQ(seed.at("worst_move_error"), nominal.at("worst_move_error"));
  EXPECT_EQ(seed.at("budget_hits"), nominal.at("budget_hits"));
  EXPECT_EQ(rem[0].at("sweeps_needed").at("max"),
            s.at("nominal").at("reference").at("sweeps_needed").at("max"));
  EXPECT_EQ(s.at("provenance").at("remedies").get<std::string>().rfind("measured", 0), 0U);
  const std::string md = read(dir_ / "r" / "report.md");
  EXPECT_NE(md.find("### Remedies (measured)"), std::string::npos);
  EXPECT_NE(md.find("| two-sided rows | f64 |"), std::string::npos) << md;
  EXPECT_NE(read(dir_ / "r" / "index.html").find("two-sided rows"), std::string::npos);
  // made by the run that writes the whole report
  const outcome shard =
      run(args({"report", sc, "--remedies", "--shard", "1/2", "--out", path("p.json")}, tail));
  EXPECT_EQ(shard.code, 2);
  EXPECT_NE(shard.err.find("--remedies: not with --shard"), std::string::npos) << shard.err;
}

TEST_F(Report, SameInputsAndSeedGiveTheSameBytesWhateverTheThreads) {
  const std::string sc = file("s.json", small_scenario());
  // one worker thread against one per core (the shared defaults ask for two)
  ASSERT_EQ(run({"report", sc, "--monte-carlo", "4", "--seed", "9", "--out", path("a"), "--threads",
                 "1", "--scalar", "f64", "--scalar", "f32", "--scalar", "q15.16"})
                .code,
            0);
  ASSERT_EQ(run(args({"report", sc, "--monte-carlo", "4", "--seed", "9", "--out", path("b")})).code,
            0);
  for (const char* f : {"report.json", "report.md", "index.html", "scenario-1-monte-carlo.csv"})
    EXPECT_EQ(read(dir_ / "a" / f), read(dir_ / "b" / f)) << f;
  // another seed draws other samples
  ASSERT_EQ(
      run(args({"report", sc, "--monte-carlo", "4", "--seed", "10", "--out", path("c")})).code, 0);
  EXPECT_NE(read(dir_ / "a" / "report.json"), read(dir_ / "c" / "report.json"));
}

TEST_F(Report, ShardsMergeIntoTheSameReportByteForByte) {
  const std::string a = file("a.json", small_scenario());
  json other = small_scenario();
  other["name"] = "second";
  const std::string b = file("b.json", other);
  const std::vector<std::string> common = {"--monte-carlo", "5", "--seed", "3"};
  std::vector<std::string> whole = args({"report", a, b, "--out", path("whole")});
  whole.insert(whole.end(), common.begin(), common.end());
  ASSERT_EQ(run(whole).code, 0);
  for (const char* k : {"1", "2", "3"}) {
    std::vector<std::string> part = args(
        {"report", a, b, "--shard", std::string(k) + "/3", "--out", path(std::string("p") + k)});
    part.insert(part.end(), common.begin(), common.end());
    const outcome o = run(part);
    ASSERT_EQ(o.code, 0) << o.err;
  }
  // in any order
  const outcome m = run({"merge", path("p3"), path("p1"), path("p2"), "--out", path("merged")});
  ASSERT_EQ(m.code, 0) << m.err;
  const std::string single = read(dir_ / "whole" / "report.json");
  EXPECT_FALSE(single.empty());
  EXPECT_EQ(read(dir_ / "merged" / "report.json"), single);
  EXPECT_EQ(read(dir_ / "merged" / "index.html"), read(dir_ / "whole" / "index.html"));
  EXPECT_EQ(json::parse(single).at("scenarios").at(1).at("monte_carlo").at("per_sample").size(),
            5U);
}

TEST_F(Report, MergeRefusesPartsThatDoNotBelongTogether) {
  const std::string sc = file("s.json", small_scenario());
  const auto part = [&](const std::string& k, const std::string& seed, const std::string& out) {
    ASSERT_EQ(run(args({"report", sc, "--monte-carlo", "2", "--seed", seed, "--shard", k,
                        "--no-precision-sweep", "--out", path(out)}))
                  .code,
              0);
  };
  part("1/2", "1", "p1");
  part("2/2", "1", "p2");
  part("2/2", "2", "q2");
  const auto refused = [&](std::vector<std::string> a, const std::string& what) {
    a.insert(a.begin(), "merge");
    a.insert(a.end(), {"--out", path("m")});
    const outcome o = run(a);
    EXPECT_EQ(o.code, 2) << what;
    EXPECT_EQ(o.err.find('\n'), o.err.size() - 1) << o.err;
    EXPECT_NE(o.err.find(what), std::string::npos) << "expected '" << what << "' in: " << o.err;
    EXPECT_EQ(o.out, "") << "nothing on standard output when nothing was written";
    EXPECT_FALSE(fs::exists(path("m")));
  };
  refused({path("p1")}, "part 2 of 2 is missing");
  refused({"/dev/zero"}, "/dev/zero: (file): expected at most 16 MiB of JSON");
  refused({path("p1"), path("p1")}, "part 1 of 2 is given twice");
  refused({path("p1"), path("q2")}, "settings: the same settings as");
  std::ofstream(path("junk.json")) << "{\"schema\": \"something else\"}";
  refused({path("p1"), path("junk.json")}, "junk.json: schema: a qmpc report part");
  std::ofstream(path("broken.json")) << "{\"schema\": ";
  refused({path("broken.json")}, "broken.json: (document): expected a qmpc report part");
  std::ofstream(path("twice.json")) << "{\"schema\": 1, \"schema\": 2}";
  refused({path("p1"), path("twice.json")}, "twice.json: schema: expected the key once");
  // the same file name with other content is another input
  json changed = small_scenario();
  changed["weights"]["input_rate"] = 0.2;
  file("s.json", changed);
  part("2/2", "1", "c2");
  refused({path("p1"), path("c2")}, "the same scenario files");
  expect_no_temporaries();
}

// A representation that cannot hold the data has no numbers in any sample: its samples fail
// with the reason, the spread is taken over none of them and says so, and the others are
// summarised as usual.
TEST_F(Report, MonteCarloSamplesOfAFormatThatDoesNotFitHaveNoNumbers) {
  const std::string sc = file("s.json", small_scenario());
  const outcome o = run({"report", sc, "--scalar", "f64", "--scalar", "q7.24", "--monte-carlo", "3",
                         "--no-precision-sweep", "--out", path("r")});
  ASSERT_EQ(o.code, 0) << o.err;
  std::ifstream in(dir_ / "r" / "report.json");
  const json mc = json::parse(in).at("scenarios").at(0).at("monte_carlo");
  for (const json& smp : mc.at("per_sample")) {
    const json& q = smp.at("representations").at(1);
    EXPECT_EQ(q.at("verdict"), "fail");
    EXPECT_TRUE(q.at("closed_loop_divergence_u_relative").is_null());
    EXPECT_TRUE(q.at("worst_du_violation_fraction").is_null());
    EXPECT_EQ(q.at("steps"), 0);
    EXPECT_NE(q.at("reasons").at(0).get<std::string>().find("does not fit q7.24"),
              std::string::npos);
    EXPECT_TRUE(
        smp.at("representations").at(0).at("closed_loop_divergence_u_relative").is_number());
  }
  const json& f64 = mc.at("summary").at(0);
  const json& q = mc.at("summary").at(1);
  EXPECT_EQ(f64.at("closed_loop_divergence_u_relative").at("samples"), 3);
  EXPECT_EQ(q.at("fail"), 3);
  EXPECT_EQ(q.at("closed_loop_divergence_u_relative").at("samples"), 0);
  EXPECT_TRUE(q.at("closed_loop_divergence_u_relative").at("max").is_null());
  EXPECT_TRUE(q.at("budget_hit_rate").is_null());
  EXPECT_TRUE(q.at("worst_sample").is_null());
  const std::string md = read(dir_ / "r" / "report.md");
  EXPECT_NE(md.find("| q7.24 | 0 | 0 | 3 | - / - / - (over 0 of 3 samples) | - / - / - (over 0 "
                    "of 3 samples) | - | 0 | - |"),
            std::string::npos)
      << md;
}

// Parts come from other machines: each is checked in full, field by field, and a tampered one
// is refused in one line naming the part and the field, with nothing written.
TEST_F(Report, MergeRefusesATamperedPartNamingTheField) {
  const std::string sc = file("s.json", small_scenario());
  for (const char* k : {"1", "2"})
    ASSERT_EQ(run(args({"report", sc, "--monte-carlo", "4", "--seed", "5", "--shard",
                        std::string(k) + "/2", "--no-precision-sweep", "--out",
                        path(std::string("p") + k)}))
                  .code,
              0);
  std::ifstream in(path("p1"));
  const json p1 = json::parse(in);
  // shard 1 of 2 holds samples 0 and 2
  ASSERT_EQ(p1.at("scenarios").at(0).at("samples").size(), 2U);
  ASSERT_EQ(p1["scenarios"][0]["samples"][1]["index"], 2);
  ASSERT_EQ(run({"merge", path("p1"), path("p2"), "--out", path("ok")}).code, 0);

  struct tamper {
    std::function<void(json&)> change;
    std::string expected; ///< in the one line, after the part's name
  };
  const std::string s0 = "scenarios[0].samples";
  const std::vector<tamper> cases = {
      {[](json& j) { j["scenarios"][0]["samples"][1]["index"] = -1; },
       s0 + "[1].index: expected a non-negative integer, found the number -1"},
      {[](json& j) { j["scenarios"][0]["samples"][1]["index"] = 9; },
       "samples[].index: an index below 4 (the samples of the run), found 9"},
      {[](json& j) { j["scenarios"][0]["samples"][1]["index"] = 1; },
       "samples[].index: sample 1 only once, in part 2"},
      {[](json& j) { j["scenarios"][0]["samples"][1]["index"] = 0; },
       "samples[].index: sample 0 only once, in part 1"},
      {[](json& j) { j["scenarios"][0]["samples"].erase(1); },
       "samples: 4 Monte-Carlo samples in all, found 3"},
      {[](json& j) { j["scenarios"][0]["samples"][0]["representations"][0]["budget_hits"] = "5"; },
       s0 + "[0].representations[0].budget_hits: expected"},
      {[](json& j) { j["scenarios"][0]["samples"][0]["representations"][0]["verdict"] = "fine"; },
       s0 + "[0].representations[0].verdict: expected"},
      {[](json& j) {
         j["scenarios"][0]["samples"][0]["reference"] = json::array({1.0, "x"});
       },
       s0 + "[0].reference[1]: expected"},
      {[](json& j) { j["scenarios"][0]["samples"][0].erase("xm"); }, s0 + "[0].xm: missing"},
      {[](json& j) { j["scenarios"][0]["samples"][0]["surprise"] = 1; },
       s0 + "[0].surprise: not a field of this document"},
      {[](json& j) { j["scenarios"][0]["nominal"]["representations"][0]["steps"] = 1.5; },
       "scenarios[0].nominal.representations[0].steps: expected"},
      {[](json& j) { j["scenarios"][0]["nominal"]["representations"][0]["worst_kkt"] = nullptr; },
       "scenarios[0].nominal.representations[0].worst_kkt: expected"},
      {[](json& j) { j["part"]["index"] = "1"; }, "part.index: expected"},
      {[](json& j) { j["settings"]["monte_carlo_samples"] = -4; },
       "settings.monte_carlo_samples: expected"},
  };
  for (std::size_t c = 0; c < cases.size(); ++c) {
    json t = p1;
    cases[c].change(t);
    const std::string name = file("t" + std::to_string(c) + ".json", t);
    const outcome o = run({"merge", name, path("p2"), "--out", path("m")});
    EXPECT_EQ(o.code, 2) << cases[c].expected;
    EXPECT_EQ(o.err.find('\n'), o.err.size() - 1) << o.err;
    EXPECT_NE(o.err.find(name + ": "), std::string::npos) << "the part is named: " << o.err;
    EXPECT_NE(o.err.find(cases[c].expected), std::string::npos)
        << "expected '" << cases[c].expected << "' in: " << o.err;
    EXPECT_FALSE(fs::exists(path("m")));
  }
  expect_no_temporaries();
}

TEST_F(Report, TextFromInputFilesIsEscapedInHtmlAndMarkdown) {
  json j = small_scenario();
  j["name"] = "<script>alert(1)</script>";
  j["description"] = "a | b *c* _d_ [e](http://x) </script><img src=x onerror=alert(2)> & \"q\"";
  const std::string sc = file("s.json", j);
  ASSERT_EQ(run(args({"report", sc, "--no-precision-sweep", "--out", path("r")})).code, 0);
  const std::string html = read(dir_ / "r" / "index.html");
  EXPECT_EQ(html.find("<script>alert"), std::string::npos);
  EXPECT_EQ(html.find("<img"), std::string::npos);
  EXPECT_NE(html.find("&lt;script&gt;alert(1)&lt;/script&gt;"), std::string::npos);
  // every <script> element is one of the report's: the plot specifications and two programs
  std::size_t scripts = 0;
  for (std::size_t at = html.find("<script"); at != std::string::npos;
       at = html.find("<script", at + 1))
    ++scripts;
  std::size_t plots = 0;
  for (std::size_t at = html.find("<div class=\"plot\""); at != std::string::npos;
       at = html.find("<div class=\"plot\"", at + 1))
    ++plots;
  EXPECT_EQ(scripts, plots + 2);
  const std::string md = read(dir_ / "r" / "report.md");
  EXPECT_EQ(md.find("<script"), std::string::npos);
  EXPECT_EQ(md.find("<img"), std::string::npos);
  EXPECT_NE(md.find("&lt;script&gt;alert(1)&lt;/script&gt;"), std::string::npos);
  EXPECT_NE(md.find("a \\| b \\*c\\* \\_d\\_ \\[e\\](http://x)"), std::string::npos);
  EXPECT_EQ(reports::markdown_escape("x|y\nz"), "x\\|y z");
  EXPECT_EQ(reports::html_escape("<a href=\"'\">&</a>"),
            "&lt;a href=&quot;&#39;&quot;&gt;&amp;&lt;/a&gt;");
}

TEST_F(Report, NeverLeavesAHalfWrittenOrForeignDirectory) {
  const std::string sc = file("s.json", small_scenario());
  // a directory that is not a report is not replaced
  fs::create_directories(path("mine"));
  std::ofstream(path("mine/notes.txt")) << "keep me";
  outcome o = run(args({"report", sc, "--no-precision-sweep", "--out", path("mine")}));
  EXPECT_EQ(o.code, 2);
  EXPECT_NE(o.err.find("mine: (output): expected an empty directory or an earlier report"),
            std::string::npos)
      << o.err;
  EXPECT_EQ(read(dir_ / "mine" / "notes.txt"), "keep me");
  // an earlier report is replaced whole
  ASSERT_EQ(run(args({"report", sc, "--no-precision-sweep", "--out", path("r")})).code, 0);
  std::ofstream(path("r/stale.csv")) << "old";
  ASSERT_EQ(run(args({"report", sc, "--no-precision-sweep", "--out", path("r")})).code, 0);
  EXPECT_FALSE(fs::exists(path("r/stale.csv")));
  EXPECT_TRUE(fs::exists(path("r/report.json")));
  // a bad input leaves the earlier report as it was
  const std::string before = read(dir_ / "r" / "report.json");
  o = run(args({"report", sc, "--no-precision-sweep", "--scalar", "q99.99", "--out", path("r")}));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(read(dir_ / "r" / "report.json"), before);
  // a file where the directory should be
  std::ofstream(path("afile")) << "x";
  o = run(args({"report", sc, "--no-precision-sweep", "--out", path("afile")}));
  EXPECT_EQ(o.code, 2);
  EXPECT_NE(o.err.find("expected a directory, found a file"), std::string::npos) << o.err;
  expect_no_temporaries();
}

TEST_F(Report, MonteCarloNeedsAnEnvelopeAndShardsAreChecked) {
  json j = small_scenario();
  j.erase("envelope");
  const std::string sc = file("s.json", j);
  outcome o = run(args({"report", sc, "--monte-carlo", "2", "--out", path("r")}));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err.find('\n'), o.err.size() - 1) << o.err;
  EXPECT_NE(o.err.find(sc + ": envelope: an envelope"), std::string::npos) << o.err;
  for (const char* bad : {"0/2", "3/2", "1/0", "2", "a/b", "1/2/3"}) {
    o = run(args({"report", sc, "--shard", bad, "--out", path("p")}));
    EXPECT_EQ(o.code, 2) << bad;
    EXPECT_NE(o.err.find("--shard: expected K/N"), std::string::npos) << o.err;
  }
  o = run(args({"report", sc, "--seed", "-1", "--out", path("r")}));
  EXPECT_EQ(o.code, 2);
  EXPECT_NE(o.err.find("--seed: expected an integer"), std::string::npos) << o.err;
  EXPECT_FALSE(fs::exists(path("r")));
  EXPECT_FALSE(fs::exists(path("p")));
}

TEST(Envelope, ParsedWithFieldsNamedInErrors) {
  json j = small_scenario();
  const scenario sc = parse_scenario(j.dump(), "e.json");
  ASSERT_TRUE(sc.envelope.has_value());
  EXPECT_EQ(sc.envelope->state.min(0), -0.5);
  EXPECT_EQ(sc.envelope->u_prev.min, sc.u_prev); // left out: the scenario's own value
  const auto refused = [](json doc, const std::string& what) {
    try {
      (void)parse_scenario(doc.dump(), "e.json");
      ADD_FAILURE() << "accepted; expected " << what;
    } catch (const scenario_error& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  json bad = small_scenario();
  bad["envelope"]["state"]["min"] = {1.0, 0.0};
  refused(bad, "e.json: envelope.state.min[0]: expected at most envelope.state.max[0]");
  bad = small_scenario();
  bad["envelope"]["reference"]["max"] = {1.0, 2.0};
  refused(bad, "envelope.reference.max: expected 1 numbers, found 2");
  bad = small_scenario();
  bad["envelope"]["u_prev"] = {{"min", -100}, {"max", 0}};
  refused(bad, "envelope.u_prev.min[0]: expected at least constraints.u_min[0]");
  bad = small_scenario();
  bad["envelope"]["state"].erase("max");
  refused(bad, "envelope.state");
}

TEST(Envelope, DrawsDependOnlyOnSeedAndIndexAndStayInTheBox) {
  const scenario sc = parse_scenario(small_scenario().dump(), "e.json");
  for (std::uint64_t i = 0; i < 200; ++i) {
    const scenario a = draw_from_envelope(sc, 5, i);
    const scenario b = draw_from_envelope(sc, 5, i);
    EXPECT_EQ(*a.xm, *b.xm);
    for (Eigen::Index k = 0; k < 2; ++k) {
      EXPECT_GE((*a.xm)(k), sc.envelope->state.min(k));
      EXPECT_LE((*a.xm)(k), sc.envelope->state.max(k));
    }
    EXPECT_EQ(*a.xm_prev, *a.xm); // no state_increment box: at rest
    EXPECT_EQ(a.x.head(2), vector<double>::Zero(2));
    EXPECT_EQ(a.u_prev, sc.u_prev);
  }
  EXPECT_NE(*draw_from_envelope(sc, 5, 0).xm, *draw_from_envelope(sc, 5, 1).xm);
  EXPECT_NE(*draw_from_envelope(sc, 5, 0).xm, *draw_from_envelope(sc, 6, 0).xm);
}

} // namespace
} // namespace qmpc::test
