// The qmpc program as a user runs it: `solve --json` reads back exactly, errors are one line
// with exit code 2.

#include "qmpc_test_paths.hpp"
#include "support/scenario_files.hpp"
#include <qmpc/core/kkt.hpp>
#include <qmpc/core/scenario.hpp>
#include <qmpc/verify/check.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

namespace qmpc::test {
namespace {

struct run_result {
  int exit_code;
  std::string out;
};

/// Runs the qmpc program with arguments; stdout is captured, stderr is captured into err.
run_result run(const std::string& args, std::string* err = nullptr) {
  // one file per test process: ctest runs the cases of this program in parallel
  const std::string err_file =
      std::string(QMPC_TEST_TMP) + "/cli_stderr_" + std::to_string(getpid()) + ".txt";
  const std::string cmd = std::string(QMPC_CLI_PATH) + " " + args + " 2>" + err_file;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) return {-1, ""};
  std::string out;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) out.append(buf.data(), n);
  const int status = pclose(pipe);
  if (err != nullptr) {
    FILE* f = std::fopen(err_file.c_str(), "r");
    err->clear();
    if (f != nullptr) {
      while ((n = fread(buf.data(), 1, buf.size(), f)) > 0) err->append(buf.data(), n);
      std::fclose(f);
    }
  }
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

// The numbers read back exactly, and they are right: the KKT residuals printed are those an
// independent evaluation of the printed dU and lambda on the exact QP gives.
TEST(Cli, SolveJsonReadsBackExactlyAndAgreesWithAnIndependentEvaluation) {
  const run_result r = run("solve " + quad + " --json");
  ASSERT_EQ(r.exit_code, 0);
  const nlohmann::json doc = nlohmann::json::parse(r.out);
  ASSERT_TRUE(doc.is_array());
  ASSERT_EQ(doc.size(), 3U);
  const scenario sc = load_scenario(quad);
  const verify::solve_report rep = verify::run_solve(sc, {"f64", "f32", "q15.16"});
  const auto s = build_qp<reference>(sc.problem);
  const qp_instance<reference> exact =
      instantiate(s, matrix_cast<reference>(sc.x), matrix_cast<reference>(sc.reference),
                  matrix_cast<reference>(sc.u_prev));
  const char* names[] = {"f64", "f32", "q15.16"};
  for (std::size_t i = 0; i < 3; ++i) {
    const auto& o = doc[i];
    EXPECT_EQ(o.at("scalar"), names[i]);
    // printed numbers read back to the very same doubles
    const auto& want = rep.results[i];
    EXPECT_EQ(o.at("dU").get<std::vector<double>>(), want.dU);
    EXPECT_EQ(o.at("lambda").get<std::vector<double>>(), want.lambda);
    EXPECT_EQ(o.at("last_dlambda2").get<double>(), want.last_dlambda2);
    EXPECT_EQ(o.at("kkt").at("primal_violation").get<double>(), want.kkt.primal_violation);
    EXPECT_EQ(o.at("sweeps").get<int>(), want.sweeps);
    EXPECT_EQ(o.at("status"), "budget_exhausted"); // the quadcopter's first QP needs ~570
    EXPECT_FALSE(o.at("converged").get<bool>());
    // the printed answer, judged again here on the exact QP
    const auto dU = o.at("dU").get<std::vector<double>>();
    const auto lambda = o.at("lambda").get<std::vector<double>>();
    vector<reference> dUr(static_cast<Eigen::Index>(dU.size()));
    vector<reference> lr(static_cast<Eigen::Index>(lambda.size()));
    for (std::size_t j = 0; j < dU.size(); ++j) dUr(static_cast<Eigen::Index>(j)) = dU[j];
    for (std::size_t j = 0; j < lambda.size(); ++j) lr(static_cast<Eigen::Index>(j)) = lambda[j];
    const kkt_residuals<reference> k = kkt(exact, dUr, lr);
    const auto& kj = o.at("kkt");
    EXPECT_EQ(kj.at("stationarity").get<double>(), static_cast<double>(k.stationarity));
    EXPECT_EQ(kj.at("primal_violation").get<double>(), static_cast<double>(k.primal_violation));
    EXPECT_EQ(kj.at("dual_violation").get<double>(), static_cast<double>(k.dual_violation));
    EXPECT_EQ(kj.at("complementarity").get<double>(), static_cast<double>(k.complementarity));
    EXPECT_GT(kj.at("primal_violation").get<double>(), 0.1); // 40 sweeps leave it infeasible
  }
  // the qp is the exact one: E read back equals the reference E rounded to double
  const matrix<double> E = matrix_cast<double>(s.E);
  const auto rowsE = doc[0].at("qp").at("E");
  for (Eigen::Index i = 0; i < E.rows(); ++i)
    for (Eigen::Index j = 0; j < E.cols(); ++j)
      EXPECT_EQ(rowsE[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)].get<double>(),
                E(i, j));
  EXPECT_EQ(doc[0].at("qp").at("row_names")[0], "du_min[move 1, input 1]");
}

TEST(Cli, HumanOutputIsATable) {
  const run_result r = run("solve " + quad + " --scalar f64 --scalar q7.24");
  ASSERT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("budget_exhausted"), std::string::npos);
  EXPECT_NE(r.out.find("q7.24"), std::string::npos);
  EXPECT_NE(r.out.find("du_max[move 1, input 1]"), std::string::npos);
}

TEST(Cli, ErrorsAreOneLineWithExitCode2) {
  std::string err;
  const std::vector<std::string> cases = {"solve " + quad + " --scalar q15.99",
                                          "solve /nonexistent.json", "solve", "frobnicate",
                                          "solve " + quad + " --scalar q40.40"};
  for (const std::string& args : cases) {
    const run_result r = run(args, &err);
    EXPECT_EQ(r.exit_code, 2) << args;
    EXPECT_EQ(r.out, "") << args;
    ASSERT_FALSE(err.empty()) << args;
    EXPECT_EQ(err.find('\n'), err.size() - 1) << args << ": " << err;
    EXPECT_EQ(err.rfind("qmpc: ", 0), 0U) << err;
  }
  // no subcommand, or a word that is none: the subcommands are named
  for (const std::string& args : {std::string(), std::string("frobnicate"), std::string("--x")}) {
    const run_result r = run(args, &err);
    EXPECT_EQ(r.exit_code, 2) << args;
    EXPECT_EQ(err.find('\n'), err.size() - 1) << args << ": " << err;
    EXPECT_NE(err.find(args.empty() ? "qmpc: expected a subcommand: solve, check, report, "
                                    : "qmpc: '" + args + "': expected a subcommand: solve, check"),
              std::string::npos)
        << err;
    EXPECT_NE(err.find(", certify"), std::string::npos) << err;
  }
  // a number option takes a finite number in its range: not "nan" (which every comparison
  // lets through), nor an infinity
  for (const std::string& option :
       {"check " + quad + " --max-work nan", "check " + quad + " --max-work inf",
        "check " + quad + " --max-work 0", "report " + quad + " --max-work nan",
        "solve " + quad + " --max-work -1", "recommend " + quad + " --accuracy nan",
        "recommend " + quad + " --rate-hz nan", "recommend " + quad + " --clock-mhz inf"}) {
    const run_result r = run(option, &err);
    EXPECT_EQ(r.exit_code, 2) << option;
    EXPECT_EQ(err.find('\n'), err.size() - 1) << option << ": " << err;
    EXPECT_NE(err.find("expected a"), std::string::npos) << option << ": " << err;
  }
}

// A format that cannot hold the offline data is a finding about that format, not an input
// error: the others are solved as usual.
TEST(Cli, DataThatDoesNotFitIsAFinding) {
  std::string err;
  const run_result r = run("solve " + narrow + " --scalar f64 --scalar q7.24", &err);
  EXPECT_EQ(r.exit_code, 0) << err;
  EXPECT_NE(r.out.find("q7.24          data does not fit"), std::string::npos) << r.out;
  // 1 / T_ii reaches about 6129
  EXPECT_NE(r.out.find("1 / T_ii: entry (12, 1) = 6129.28"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("does not fit q7.24"), std::string::npos) << r.out;
  const run_result any = run("solve " + quad + " --scalar q20.20 --scalar q1.14 --json", &err);
  EXPECT_EQ(any.exit_code, 0) << err;
  const nlohmann::json doc = nlohmann::json::parse(any.out);
  EXPECT_EQ(doc[0].at("scalar"), "q20.20");
  EXPECT_TRUE(doc[0].at("unfit").is_null());
  EXPECT_EQ(doc[1].at("status"), "data_does_not_fit");
  EXPECT_EQ(doc[1].at("unfit").at("matrix"), "unconstrained gain -E^-1 Fx");
  // -5.14 needs the range of q3.x, [-8, 8); q1.14 has one integer bit
  EXPECT_EQ(doc[1].at("unfit").at("integer_bits_needed"), 3);
  EXPECT_EQ(doc[1].at("unfit").at("integer_bits_available"), 1);
}

// The defaults work on every built-in scenario: check and report succeed, every default
// representation gets a verdict, one that cannot hold the data is a fail with the reason, and
// the report's nominal run says what the check command says.
// (Under the sanitizers the motor-lag quadcopter is reported without the precision sweep; the
// other quadcopter keeps it, so the 32-format sweep of a realistic loop runs under them too.)
TEST(Cli, EveryBuiltInScenarioChecksAndReportsWithTheDefaults) {
  const std::string dir = std::string(QMPC_TEST_TMP) + "/cli_builtin_" + std::to_string(getpid());
  int scenarios = 0;
  for (const auto& entry : std::filesystem::directory_iterator(QMPC_SCENARIO_DIR)) {
    if (entry.path().extension() != ".json") continue;
    ++scenarios;
    const std::string file = entry.path().string();
    std::string err;
    const run_result c = run("check " + file + " --json", &err);
    ASSERT_EQ(c.exit_code, 0) << file << ": " << err;
    const nlohmann::json doc = nlohmann::json::parse(c.out);
    std::vector<std::string> scalars;
    for (const auto& r : doc.at("representations")) {
      scalars.push_back(r.at("scalar"));
      const std::string verdict = r.at("verdict");
      EXPECT_TRUE(verdict == "pass" || verdict == "warn" || verdict == "fail") << verdict;
      if (!r.at("unfit").is_null()) {
        EXPECT_EQ(verdict, "fail") << file;
        EXPECT_GT(r.at("unfit").at("integer_bits_needed"),
                  r.at("unfit").at("integer_bits_available"));
      }
    }
    EXPECT_EQ(scalars, (std::vector<std::string>{"f64", "f32", "q15.16", "q7.24"})) << file;
    std::string options;
#ifdef QMPC_TEST_SANITIZED
    // under the sanitizers a quadcopter's precision sweep (32 formats) takes 7 of its 10 s
    if (entry.path().filename() == "quadcopter_rate_motor_lag.json")
      options = " --no-precision-sweep";
#endif
    const run_result rep = run("report " + file + options + " --out " + dir, &err);
    ASSERT_EQ(rep.exit_code, 0) << file << ": " << err;
    for (const char* f : {"index.html", "report.md", "report.json"})
      EXPECT_TRUE(std::filesystem::is_regular_file(std::filesystem::path(dir) / f)) << f;
    std::ifstream in(std::filesystem::path(dir) / "report.json");
    const nlohmann::json report = nlohmann::json::parse(in);
    const nlohmann::json& nominal = report.at("scenarios").at(0).at("nominal");
    ASSERT_EQ(nominal.at("representations").size(), 4U) << file;
    // the report's nominal run is the same check: the same verdict and numbers for each
    // representation as the check command printed
    for (std::size_t i = 0; i < 4; ++i) {
      const nlohmann::json& a = doc.at("representations").at(i);
      const nlohmann::json& b = nominal.at("representations").at(i);
      for (const char* key :
           {"scalar", "verdict", "steps", "budget_hits", "fixed_events", "closed_loop_divergence_u",
            "worst_move_error", "worst_du_violation", "unfit"})
        EXPECT_EQ(a.at(key), b.at(key)) << file << " " << scalars[i] << " " << key;
    }
  }
  EXPECT_GE(scenarios, 6);
  std::filesystem::remove_all(dir);
}

// check runs the representations (and with --remedies the settings) on several threads: what it
// prints, text or JSON, is the same bytes whatever their number, one more than the work included.
TEST(Cli, CheckPrintsTheSameBytesWhateverTheThreads) {
  for (const std::string& args :
       {"check " + quad + " --steps 25", "check " + quad + " --steps 25 --json",
        "check " + narrow + " --remedies --steps 20 --json"}) {
    std::string err;
    const run_result one = run(args + " --threads 1", &err);
    ASSERT_EQ(one.exit_code, 0) << args << ": " << err;
    ASSERT_GT(one.out.size(), 500U) << args;
    for (const char* threads : {"2", "5"}) {
      const run_result more = run(args + " --threads " + threads, &err);
      ASSERT_EQ(more.exit_code, 0) << args << ": " << err;
      EXPECT_EQ(more.out, one.out) << args << " --threads " << threads;
    }
  }
}

// A run that may take longer than the cap is refused before it starts, in one line, with nothing
// written; the estimate is what a terminal shows before the progress bar.
TEST(Cli, MaxWorkRefusesARunBeforeItStarts) {
  const std::string dir = std::string(QMPC_TEST_TMP) + "/cli_max_work_" + std::to_string(getpid());
  std::string err;
  for (const std::string& args :
       {"check " + quad + " --max-work 1000", "report " + quad + " --max-work 1e3 --out " + dir}) {
    const run_result r = run(args, &err);
    EXPECT_EQ(r.exit_code, 2) << args;
    EXPECT_EQ(r.out, "");
    EXPECT_EQ(err.find('\n'), err.size() - 1) << err;
    EXPECT_NE(err.find("qmpc: --max-work: expected at most 1e+03 multiply-accumulates, and this "
                       "run may take at most "),
              std::string::npos)
        << err;
  }
  EXPECT_FALSE(std::filesystem::exists(dir));
  // a cap above the estimate lets the run go
  const run_result ok = run("check " + quad + " --steps 2 --scalar f32 --max-work 1e12", &err);
  EXPECT_EQ(ok.exit_code, 0) << err;
  // solve: the QP in each representation at its full budget. The quadcopter: 9 variables, 36
  // rows, 6 augmented states, 3 inputs and outputs; a sweep is 36 x 39 = 1404 multiply-
  // accumulates (each row's sum, its own term, w / T_ii, the stop test's square), 40 of them
  // 56160; x_unc, K and dU take 81 + 648 + 324 and the KKT residuals 729 + 324: 58266 a
  // representation, 174798 for the default three (Archetype.TheWorkEstimateBoundsTheSteps-
  // CountedProducts counts the step's products against it)
  const run_result solve = run("solve " + quad + " --max-work 1.6e5", &err);
  EXPECT_EQ(solve.exit_code, 2);
  EXPECT_EQ(solve.out, "");
  EXPECT_EQ(err, "qmpc: --max-work: expected at most 1.6e+05 multiply-accumulates, and this run "
                 "may take at most 1.7e+05 multiply-accumulates in 3 QP solves; lower the "
                 "scenario's solver.max_sweeps or the number of --scalar, or raise --max-work\n");
  const run_result solved = run("solve " + quad + " --scalar f64 --max-work 58266", &err);
  EXPECT_EQ(solved.exit_code, 0) << err;
  EXPECT_EQ(run("solve " + quad + " --scalar f64 --max-work 58265", &err).exit_code, 2) << err;
}

TEST(Cli, ReportShowsAProgressBarOnATerminalOnly) {
  const std::string dir = std::string(QMPC_TEST_TMP) + "/cli_progress_" + std::to_string(getpid());
  const std::string report = "report " + std::string(QMPC_SCENARIO_DIR) +
                             "/quadcopter_rate.json --steps 3 --scalar f64 "
                             "--no-precision-sweep --monte-carlo 3 --out " +
                             dir;
  // script(1) gives the program a terminal; its output is what the terminal showed
  const std::string tty_cmd =
      "script -qec '" + std::string(QMPC_CLI_PATH) + " " + report + "' /dev/null";
  FILE* pipe = popen(tty_cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string shown;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) shown.append(buf.data(), n);
  EXPECT_EQ(pclose(pipe), 0) << shown;
  // the reference loop, 3 samples, then the one representation
  EXPECT_NE(shown.find("] 5/5 runs"), std::string::npos) << shown;
  // the work estimate comes first
  EXPECT_EQ(shown.rfind("qmpc report: at most ", 0), 0U) << shown;
  EXPECT_NE(shown.find(" multiply-accumulates in "), std::string::npos) << shown;
  std::string err;
  const run_result r = run(report, &err);
  EXPECT_EQ(r.exit_code, 0) << err;
  EXPECT_EQ(err, "") << "no progress bar when stderr is not a terminal";
  std::filesystem::remove_all(dir);
}

TEST(Cli, HelpExplainsEveryOption) {
  const run_result r = run("solve --help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* s : {"--scalar", "--json", "scenario"})
    EXPECT_NE(r.out.find(s), std::string::npos) << s;
}

} // namespace
} // namespace qmpc::test
