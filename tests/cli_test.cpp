// The qmpc program as a user runs it: `solve --json` reads back exactly, errors are one line
// with exit code 2.

#include "solve.hpp"

#include <qmpc/core/qp.hpp>
#include <qmpc/numerics/scalar_traits.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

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

const std::string quad = std::string(QMPC_SCENARIO_DIR) + "/quadcopter_rate.json";
const std::string narrow = std::string(QMPC_SCENARIO_DIR) + "/double_integrator_constrained.json";

TEST(Cli, SolveJsonHasEveryKeyAndReadsBackExactly) {
  const run_result r = run("solve " + quad + " --json");
  ASSERT_EQ(r.exit_code, 0);
  const nlohmann::json doc = nlohmann::json::parse(r.out);
  ASSERT_TRUE(doc.is_array());
  ASSERT_EQ(doc.size(), 3U);
  const scenario sc = load_scenario(quad);
  const cli::solve_report rep = cli::run_solve(sc, {"f64", "f32", "q15.16"});
  const char* names[] = {"f64", "f32", "q15.16"};
  for (std::size_t i = 0; i < 3; ++i) {
    const auto& o = doc[i];
    EXPECT_EQ(o.at("scalar"), names[i]);
    for (const char* key :
         {"qp", "dU", "lambda", "sweeps", "status", "converged", "last_dlambda2", "kkt"})
      EXPECT_TRUE(o.contains(key)) << key;
    for (const char* key : {"E", "F", "M", "gamma", "row_names"})
      EXPECT_TRUE(o.at("qp").contains(key)) << key;
    for (const char* key :
         {"stationarity", "primal_violation", "dual_violation", "complementarity"})
      EXPECT_TRUE(o.at("kkt").contains(key)) << key;
    // printed numbers read back to the very same doubles
    const auto& want = rep.results[i];
    EXPECT_EQ(o.at("dU").get<std::vector<double>>(), want.dU);
    EXPECT_EQ(o.at("lambda").get<std::vector<double>>(), want.lambda);
    EXPECT_EQ(o.at("last_dlambda2").get<double>(), want.last_dlambda2);
    EXPECT_EQ(o.at("kkt").at("primal_violation").get<double>(), want.kkt.primal_violation);
    EXPECT_EQ(o.at("sweeps").get<int>(), want.sweeps);
  }
  // the qp is the exact one: E read back equals the reference E rounded to double
  const auto s = build_qp<reference>(sc.problem);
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
                                          "solve /nonexistent.json",
                                          "solve",
                                          "frobnicate",
                                          "solve " + quad + " --scalar q20.20",
                                          "solve " + narrow + " --scalar q7.24"};
  for (const std::string& args : cases) {
    const run_result r = run(args, &err);
    EXPECT_EQ(r.exit_code, 2) << args;
    EXPECT_EQ(r.out, "") << args;
    ASSERT_FALSE(err.empty()) << args;
    EXPECT_EQ(err.find('\n'), err.size() - 1) << args << ": " << err;
    EXPECT_EQ(err.rfind("qmpc: ", 0), 0U) << err;
  }
  run("solve " + narrow + " --scalar q7.24", &err); // 1 / T_ii reaches about 6129
  EXPECT_NE(err.find("does not fit q7.24"), std::string::npos) << err;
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
  EXPECT_NE(shown.find("] 4/4 runs"), std::string::npos) << shown; // nominal + 3 samples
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
