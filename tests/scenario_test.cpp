// Scenario files: the shipped ones load and mean what their descriptions say; malformed ones
// are refused with the file, the field and what was expected.

#include "qmpc_test_paths.hpp"
#include <qmpc/core/model.hpp>
#include <qmpc/core/scenario.hpp>

#include <gtest/gtest.h>

#include <string>

namespace qmpc::test {
namespace {

const std::string dir = QMPC_SCENARIO_DIR;

TEST(Scenario, ShippedScenariosLoad) {
  for (const char* f : {"quadcopter_rate.json", "quadcopter_rate_motor_lag.json",
                        "wang_example_1_2.json", "wang_example_1_2_constrained.json",
                        "double_integrator.json", "double_integrator_constrained.json"}) {
    const scenario sc = load_scenario(dir + "/" + f);
    EXPECT_FALSE(sc.name.empty()) << f;
    EXPECT_TRUE(sc.warnings.empty()) << f << ": " << sc.warnings.front();
    EXPECT_EQ(sc.x.size(), sc.problem.model.states() + sc.problem.model.outputs()) << f;
  }
}

TEST(Scenario, QuadcopterIsTheIrisRateModel) {
  const scenario sc = load_scenario(dir + "/quadcopter_rate.json");
  const auto& m = sc.problem.model;
  ASSERT_EQ(m.states(), 3);
  EXPECT_NEAR(m.Bm(0, 0), 0.004 / 0.029125, 1e-15);
  EXPECT_NEAR(m.Bm(2, 2), 0.004 / 0.055225, 1e-15);
  EXPECT_EQ(sc.problem.prediction_horizon, 10);
  EXPECT_EQ(sc.problem.control_horizon, 3);
  EXPECT_EQ(sc.problem.solver.max_sweeps, 40);
}

// The motor-lag variant is given in continuous time: the ZOH must give the exact discrete
// first-order lag a = exp(-Ts / Tm) and its integral into the rate.
TEST(Scenario, ContinuousModelIsDiscretisedByZeroOrderHold) {
  const scenario sc = load_scenario(dir + "/quadcopter_rate_motor_lag.json");
  const auto& m = sc.problem.model;
  ASSERT_EQ(m.states(), 6);
  const double Ts = 0.004;
  const double Tm = 0.0125;
  const double a = std::exp(-Ts / Tm);
  EXPECT_NEAR(m.Am(3, 3), a, 1e-14);
  EXPECT_NEAR(m.Bm(3, 0), 1.0 - a, 1e-14);
  // rate from torque over one sample: (1/I) integral_0^Ts exp(-t/Tm) dt = Tm (1 - a) / I
  EXPECT_NEAR(m.Am(0, 3), Tm * (1.0 - a) / 0.029125, 1e-13);
  EXPECT_NEAR(m.Am(0, 0), 1.0, 1e-15);
}

std::string error_of(const std::string& text) {
  try {
    (void)parse_scenario(text, "bad.json");
  } catch (const scenario_error& e) {
    return e.what();
  }
  return "accepted";
}

const std::string valid = R"({"qmpc_scenario": 1, "name": "t",
  "model": {"A": [[0.8]], "B": [[0.1]], "C": [[1]]},
  "horizon": {"prediction": 10, "control": 4}, "weights": {"input_rate": 1},
  "constraints": {"u_min": -1, "u_max": 1},
  "state": {"dxm": [0.1], "y": [0.2], "u_prev": [0]}, "reference": [1]})";

std::string with(const std::string& from, const std::string& to) {
  std::string s = valid;
  const auto pos = s.find(from);
  if (pos == std::string::npos) throw std::logic_error("no '" + from + "' in the valid text");
  return s.replace(pos, from.size(), to);
}

TEST(Scenario, ErrorsNameFileFieldAndExpectation) {
  EXPECT_EQ(error_of(valid), "accepted");
  EXPECT_EQ(error_of("{").find('\n'), std::string::npos); // one line
  EXPECT_NE(error_of("{").find("bad.json: (document): valid JSON"), std::string::npos)
      << error_of("{");
  EXPECT_EQ(error_of(with(R"("B": [[0.1]])", R"("B": [[0.1], [2]])")),
            "bad.json: model.B: expected 1 rows, found 2");
  EXPECT_EQ(error_of(with(R"("control": 4)", R"("control": 11)")),
            "bad.json: horizon.control: expected at most horizon.prediction = 10, found 11");
  EXPECT_EQ(error_of(with(R"("prediction": 10)", R"("prediction": 0)")),
            "bad.json: horizon.prediction: expected an integer from 1 to 500, found 0");
  EXPECT_EQ(error_of(with(R"("A": [[0.8]])", R"("A": [["x"]])")),
            "bad.json: model.A[0][0]: expected a number, found the string \"x\"");
  EXPECT_EQ(error_of(with(R"("u_min": -1)", R"("u_min": 2)")),
            "bad.json: constraints.u_min[0]: lower bound 2.000000 exceeds constraints.u_max[0] = "
            "1.000000");
  EXPECT_EQ(error_of(with(R"("u_prev": [0])", R"("u_prev": [3])")),
            "bad.json: state.u_prev[0]: expected at most constraints.u_max[0] = 1.000000, found "
            "3.000000");
  EXPECT_EQ(error_of(with(R"("input_rate": 1)", R"("input_rate": -1)")),
            "bad.json: weights.input_rate[0]: weights must be positive, got -1.000000");
  EXPECT_NE(error_of(with(R"("C": [[1]])", R"("C": [[0]])"))
                .find("bad.json: model: the augmented "
                      "model is not controllable"),
            std::string::npos);
  EXPECT_EQ(error_of(with(R"("reference": [1])", R"("reference": [1, 2])")),
            "bad.json: reference: expected 1 numbers, found 2");
}

// The first key repeated within one object, by its path; the same key in different objects, or
// in the objects of an array, is not a repeat; text that is not JSON has none (its parse fails).
TEST(Scenario, RepeatedKeysAreFoundByTheirPath) {
  EXPECT_EQ(repeated_json_key(R"({"a": 1, "a": 2})"), "a");
  EXPECT_EQ(repeated_json_key(R"({"m": {"A": [[1]], "B": 1, "A": 2}})"), "m.A");
  EXPECT_EQ(repeated_json_key(R"({"s": [{"x": 1}, {"y": [0, {"z": 1, "z": 1}]}]})"), "s[1].y[1].z");
  EXPECT_EQ(repeated_json_key(R"({"s": [{"x": 1}, {"x": 1, "w": 0, "x": 2}], "x": 3})"), "s[1].x");
  EXPECT_EQ(repeated_json_key(R"([{"k": 1}, {"k": 2}])"), std::nullopt);
  EXPECT_EQ(repeated_json_key(R"({"a": {"x": 1}, "b": {"x": 1}, "x": {}})"), std::nullopt);
  EXPECT_EQ(repeated_json_key(R"({"a": 1, "b": )"), std::nullopt);
  EXPECT_EQ(repeated_json_key(R"({"a": 1} {"a": 1, "a": 1})"), std::nullopt); // not one document
  EXPECT_EQ(repeated_json_key(R"({"a\u0001": 1, "a\u0001": 2})"), "a\\x01");  // printable
}

TEST(Scenario, UnknownFieldsAreWarningsThatNameThem) {
  const scenario sc = parse_scenario(with(R"("name": "t")", R"("name": "t", "colour": 3)"), "f");
  ASSERT_EQ(sc.warnings.size(), 1U);
  EXPECT_EQ(sc.warnings[0], "f: colour: unknown field, ignored");
}

// The reader fills every box of an envelope (those it was not given with the scenario's own
// values); an envelope built in code with a box missing is refused by name, not read past its end.
TEST(Scenario, AnEnvelopeWithABoxMissingIsRefusedByName) {
  scenario sc = load_scenario(dir + "/quadcopter_rate.json");
  ASSERT_TRUE(sc.envelope);
  const scenario drawn = draw_from_envelope(sc, 1, 0);
  EXPECT_EQ(drawn.reference.size(), sc.reference.size());
  sc.envelope->u_prev = {};
  try {
    (void)draw_from_envelope(sc, 1, 0);
    ADD_FAILURE() << "an envelope without u_prev was drawn from";
  } catch (const scenario_error& e) {
    EXPECT_NE(std::string(e.what()).find("quadcopter_rate.json: envelope.u_prev: expected min and "
                                         "max of 3 entries each, found 0 and 0"),
              std::string::npos)
        << e.what();
  }
}

} // namespace
} // namespace qmpc::test
