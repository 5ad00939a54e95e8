// The catalogue of bad inputs: for every command, each must be refused with one line on
// stderr naming the file, the field and what was expected, exit code 2, no crash and no output
// file left behind.

#include "qmpc_test_paths.hpp"
#include "support/run_app.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

namespace qmpc::test {
namespace {

namespace fs = std::filesystem;

const std::string valid = R"({"qmpc_scenario": 1, "name": "t",
  "model": {"A": [[0.8]], "B": [[0.1]], "C": [[1]]},
  "horizon": {"prediction": 10, "control": 4}, "weights": {"input_rate": 1},
  "constraints": {"u_min": -1, "u_max": 1, "du_min": -0.5, "du_max": 0.5},
  "state": {"xm": [0.1], "xm_prev": [0], "u_prev": [0]}, "reference": [1]})";

std::string with(const std::string& from, const std::string& to) {
  std::string s = valid;
  const auto pos = s.find(from);
  if (pos == std::string::npos) throw std::logic_error("no '" + from + "' in the valid text");
  return s.replace(pos, from.size(), to);
}

class BadInput : public ::testing::TestWithParam<const char*> {
protected:
  void SetUp() override {
    // one directory per test process: ctest runs the cases in parallel
    dir_ = fs::path(QMPC_TEST_TMP) /
           ("bad_input_" + std::string(GetParam()) + "_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string file(const std::string& name, const std::string& text) const {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }
  /// The command's arguments for a scenario file (check runs two steps, to stay short).
  std::vector<std::string> args_for(const std::string& path,
                                    const std::vector<std::string>& extra = {}) const {
    std::vector<std::string> args = {GetParam(), path};
    if (std::string(GetParam()) != "solve") {
      args.emplace_back("--steps");
      args.emplace_back("2");
    }
    if (std::string(GetParam()) == "report") args.emplace_back("--no-precision-sweep");
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
  }
  /// Runs the command on the file; expects exit 2, one line naming file and `field`, and no
  /// output file.
  void expect_refused(const std::string& path, const std::string& field,
                      std::vector<std::string> extra = {}) {
    const std::string out_file = (dir_ / "out.txt").string();
    std::vector<std::string> args = args_for(path, extra);
    // report writes a directory (--out), the others a file (--output)
    args.emplace_back(std::string(GetParam()) == "report" ? "--out" : "--output");
    args.push_back(out_file);
    const outcome o = run_qmpc(args);
    EXPECT_EQ(o.code, 2) << path << ": " << o.err;
    EXPECT_EQ(o.out, "");
    ASSERT_FALSE(o.err.empty());
    EXPECT_EQ(o.err.find('\n'), o.err.size() - 1) << o.err;
    EXPECT_NE(o.err.find(field), std::string::npos) << "expected '" << field << "' in: " << o.err;
    EXPECT_FALSE(fs::exists(out_file)) << "an output file was left behind";
    for (const auto& e : fs::directory_iterator(dir_))
      EXPECT_EQ(e.path().filename().string().rfind(".qmpc-", 0), std::string::npos)
          << "a temporary file was left behind";
  }
  fs::path dir_;
};

TEST_P(BadInput, InvalidJson) {
  expect_refused(file("a.json", "{\"qmpc_scenario\": 1,"), "qmpc_scenario: valid JSON");
}
TEST_P(BadInput, TruncatedFile) {
  expect_refused(file("a.json", valid.substr(0, valid.size() / 2)), ": valid JSON");
}
TEST_P(BadInput, EmptyFile) { expect_refused(file("a.json", ""), "(document): valid JSON"); }
TEST_P(BadInput, MissingField) {
  expect_refused(file("a.json", with(R"("reference": [1])", R"("unused": 0)")),
                 "reference: missing");
}
TEST_P(BadInput, WrongDimensions) {
  expect_refused(file("a.json", with(R"("C": [[1]])", R"("C": [[1, 2]])")),
                 "model.C[0]: expected 1 columns");
}
TEST_P(BadInput, StringWhereANumberBelongs) {
  expect_refused(file("a.json", with(R"("input_rate": 1)", R"("input_rate": "1")")),
                 "weights.input_rate: expected an array of 1 numbers");
}
TEST_P(BadInput, NanIsNotJson) {
  expect_refused(file("a.json", with(R"("input_rate": 1)", R"("input_rate": NaN)")),
                 "weights.input_rate: valid JSON");
}
TEST_P(BadInput, InfinityIsRefused) {
  expect_refused(file("a.json", with(R"("u_max": 1)", R"("u_max": 1e999)")),
                 "constraints.u_max: valid JSON with numbers within double's range");
}
TEST_P(BadInput, ZeroHorizon) {
  expect_refused(file("a.json", with(R"("prediction": 10)", R"("prediction": 0)")),
                 "horizon.prediction: expected an integer from 1");
}
TEST_P(BadInput, NegativeHorizon) {
  expect_refused(file("a.json", with(R"("control": 4)", R"("control": -2)")),
                 "horizon.control: expected an integer from 1");
}
TEST_P(BadInput, ControlHorizonBeyondPrediction) {
  expect_refused(file("a.json", with(R"("control": 4)", R"("control": 12)")),
                 "horizon.control: expected at most horizon.prediction");
}
TEST_P(BadInput, LowerBoundAboveUpper) {
  expect_refused(file("a.json", with(R"("u_min": -1)", R"("u_min": 3)")), "constraints.u_min[0]");
}
TEST_P(BadInput, PreviousInputOutsideItsLimits) {
  expect_refused(file("a.json", with(R"("u_prev": [0])", R"("u_prev": [-4])")),
                 "state.u_prev[0]: expected at least constraints.u_min[0]");
}
TEST_P(BadInput, NonPositiveWeight) {
  expect_refused(file("a.json", with(R"("input_rate": 1)", R"("input_rate": 0)")),
                 "weights.input_rate[0]: weights must be positive");
}
TEST_P(BadInput, UncontrollableModel) {
  expect_refused(file("a.json", with(R"("B": [[0.1]])", R"("B": [[0]])")),
                 "model: the augmented model is not controllable");
}
// A relative-degree-2 plant (C B = 0) with N_p = N_c: the last column of H is zero, and a
// weight of 1e-300 leaves E = 2(H'H + W) singular at any working precision.
TEST_P(BadInput, SingularE) {
  const std::string text = R"({"qmpc_scenario": 1, "model": {"A": [[1, 1], [0, 1]],
    "B": [[0], [1]], "C": [[1, 0]]}, "horizon": {"prediction": 2, "control": 2},
    "weights": {"input_rate": 1e-300}, "constraints": {"du_max": 1},
    "state": {"xm": [0, 0], "u_prev": [0]}, "reference": [1]})";
  expect_refused(file("a.json", text), "E: the Hessian");
}
// Not bad input: a format that cannot hold the offline data is a finding about that format,
// reported with the matrix and the entry, while the other representations run as usual.
TEST_P(BadInput, FormatTooNarrowIsAFindingNotAnError) {
  const std::string command = GetParam();
  const std::string out = (dir_ / "out").string();
  const outcome o = run_qmpc(args_for(
      std::string(QMPC_SCENARIO_DIR) + "/double_integrator_constrained.json",
      {"--scalar", "f64", "--scalar", "q7.24", command == "report" ? "--out" : "--output", out}));
  ASSERT_EQ(o.code, 0) << o.err;
  std::ifstream in(command == "report" ? out + "/report.md" : out);
  std::stringstream text;
  text << in.rdbuf();
  for (const char* want : {"entry (12, 1) = 6129.28", "does not fit q7.24"})
    EXPECT_NE(text.str().find(want), std::string::npos) << want << " in " << text.str();
}
TEST_P(BadInput, UnknownScalarName) {
  expect_refused(file("a.json", valid), "--scalar: 'q15.99' is not a valid scalar format",
                 {"--scalar", "q15.99"});
}
TEST_P(BadInput, UnwritableOutputPath) {
  const char* option = std::string(GetParam()) == "report" ? "--out" : "--output";
  const outcome o = run_qmpc(args_for(file("a.json", valid), {option, "/nonexistent-dir/out.txt"}));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err.find('\n'), o.err.size() - 1) << o.err;
  EXPECT_NE(o.err.find("/nonexistent-dir/out.txt: (output): expected a writable"),
            std::string::npos)
      << o.err;
}
TEST_P(BadInput, EnormousDimensionRefusedBeforeAllocating) {
  expect_refused(file("a.json", with(R"("prediction": 10)", R"("prediction": 2000000000)")),
                 "horizon.prediction: expected an integer from 1 to 500");
  std::string rows = "[";
  for (int i = 0; i < 65; ++i) rows += std::string(i ? "," : "") + "[0]";
  expect_refused(file("b.json", with(R"("A": [[0.8]])", "\"A\": " + rows + "]")),
                 "model.A: expected at most 64 rows");
}
// A JSON parser keeps one value of a repeated key and drops the other without a word: the
// scenario is refused, naming the key's path.
TEST_P(BadInput, ARepeatedKeyIsRefusedAndNamed) {
  expect_refused(file("a.json", with(R"("C": [[1]])", R"("C": [[1]], "A": [[0.5]])")),
                 "a.json: model.A: expected the key once (it appears twice in its object");
  expect_refused(file("b.json", with(R"("name": "t")", R"("name": "t", "name": "u")")),
                 "b.json: name: expected the key once");
}
TEST_P(BadInput, MissingFile) {
  expect_refused((dir_ / "none.json").string(), "(file): expected a readable file");
}
TEST_P(BadInput, AnEndlessFileIsReadOnlyToTheLimit) {
  expect_refused("/dev/zero", "/dev/zero: (file): expected at most 16 MiB of JSON");
}
TEST_P(BadInput, ADirectoryIsNotAScenario) {
  expect_refused(dir_.string(), "(file): expected a file, found a directory");
}
TEST_P(BadInput, UnknownFieldIsAWarningThatNamesIt) {
  std::vector<std::string> extra;
  if (std::string(GetParam()) == "report") extra = {"--out", (dir_ / "report").string()};
  const outcome o = run_qmpc(
      args_for(file("a.json", with(R"("name": "t")", R"("name": "t", "colour": 1)")), extra));
  EXPECT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.err.find("colour: unknown field, ignored"), std::string::npos) << o.err;
}

INSTANTIATE_TEST_SUITE_P(EveryCommand, BadInput, ::testing::Values("solve", "check", "report"));

} // namespace
} // namespace qmpc::test
