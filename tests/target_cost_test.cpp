// The step measured on each Cortex-M in QEMU computes exactly what the host computed, with
// repeatable counts, and a difference is caught. Built when arm-none-eabi-g++ and
// qemu-system-arm are installed (scripts/setup).

#include "qmpc_test_paths.hpp"

#include <qmpc/reports/gate.hpp>
#include <qmpc/target/measure.hpp>
#include <qmpc/target/recommend.hpp>
#include <qmpc/verify/remedies.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

namespace qmpc::test {
namespace {

scenario builtin(const std::string& name) {
  return load_scenario(std::string(QMPC_SCENARIO_DIR) + "/" + name);
}

class TargetCost : public ::testing::TestWithParam<std::string> {};

// Every representation a target runs computes, on every target, bit for bit what the host
// computed from the same recorded states.
TEST_P(TargetCost, TheTargetComputesTheHostsBits) {
  const target::toolchain tools = target::find_toolchain();
  const target::target_spec& t = target::find_target(GetParam());
  const scenario sc = builtin("quadcopter_rate.json");
  std::vector<std::string> names = {"f32", "q15.16"};
  if (t.name == "cortex-m4f") names.push_back("f64"); // double in software beside a float FPU
  if (t.name == "cortex-m0plus") names.push_back("q7.8");
  for (const std::string& name : names) {
    const target::measurement m = target::measure_step(sc, parse_scalar_name(name), t, tools);
    EXPECT_TRUE(m.bits_match) << name << " on " << t.name;
    // the loop's first unconstrained step, first constrained one and first with the most
    // sweeps (one step when the first constrained one has the most)
    ASSERT_GE(m.cases.size(), 2U);
    EXPECT_EQ(m.cases.front().host.name, "unconstrained");
    for (const target::case_cost& c : m.cases) {
      EXPECT_TRUE(c.bits_match) << name << " " << c.host.name << ": " << c.mismatch;
      EXPECT_GT(c.instructions, 0U);
      EXPECT_GT(c.modelled_cycles, 0.0);
    }
    const target::case_cost& most = m.cases.back();
    EXPECT_NE(most.host.name.find("most sweeps"), std::string::npos);
    // 40 sweeps cost more than none
    EXPECT_GT(most.instructions, 2 * m.cases.front().instructions) << name << " on " << t.name;
    EXPECT_GT(m.size.code_bytes, 0U);
    EXPECT_GT(m.size.data_bytes, 0U);
    EXPECT_GT(m.size.workspace_bytes, 0U);
    EXPECT_TRUE(m.size.heap_symbols.empty()) << "no heap: " << m.size.heap_symbols.front();
    const auto& fns = most.functions;
    const bool soft_float = !t.single_fpu && name == "f32";
    EXPECT_EQ(fns.count("__aeabi_fmul") + fns.count("__mulsf3") == 1, soft_float)
        << name << " on " << t.name;
    if (t.single_fpu && name == "f32") {
      EXPECT_GT(most.mnemonics.count("vmul.f32"), 0U) << t.name;
    }
    // a Q format of 32-bit storage multiplies through the long multiply-accumulate: where the
    // target has one, a term of a sum is one long multiply, with hardly a 32-bit multiply beside
    // it (fewer than one in ten)
    // (the dual update once took umull, mul and mla a term: 45045 multiplies beside 25953 long
    // ones on the quadcopter's M4F step with 40 sweeps)
    if (name == "q15.16" && t.name != "cortex-m0plus") {
      const auto count = [&](const char* c) {
        const auto it = most.classes.find(c);
        return it == most.classes.end() ? std::uint64_t{0} : it->second;
      };
      EXPECT_GT(count("long multiply"), 0U) << t.name;
      EXPECT_LT(10 * count("multiply"), count("long multiply")) << t.name;
    }
    // without a long multiply (the M0+) the 32 x 32 -> 64 product is four 16 x 16 ones in a
    // function of the step's own, not a call to the 64 x 64 helper (which took two thirds of the
    // q15.16 step there)
    if (name == "q15.16" && t.name == "cortex-m0plus") {
      EXPECT_EQ(fns.count("__aeabi_lmul") + fns.count("__muldi3"), 0U);
    }
    if (name == "f64" && !t.double_fpu) { // libgcc's two names of one function
      EXPECT_EQ(fns.count("__aeabi_dmul") + fns.count("__muldf3"), 1U) << t.name;
    }
  }
  if (t.name == "cortex-m4f") { // a remedy's step exported: two-sided rows (data::partner)
    scenario two = sc;
    two.problem.solver.two_sided = true;
    const target::measurement m = target::measure_step(two, parse_scalar_name("q15.16"), t, tools);
    EXPECT_TRUE(m.bits_match) << "two-sided rows on " << t.name;
    for (const target::case_cost& c : m.cases)
      EXPECT_TRUE(c.bits_match) << "two-sided " << c.host.name << ": " << c.mismatch;
  }
  // the polish divides (the rest of the step never does): on an FPU-less M0+ and on the M4F,
  // in a Q format and in f32, the target computes the host's bits
  if (t.name == "cortex-m4f" || t.name == "cortex-m0plus") {
    scenario polish = sc;
    polish.problem.solver.max_sweeps = 5;
    polish.problem.solver.polish_rounds = 50;
    polish.problem.solver.kkt_tolerance = 1e-2;
    for (const char* name : {"q15.16", "f32"}) {
      const target::measurement m = target::measure_step(polish, parse_scalar_name(name), t, tools);
      EXPECT_TRUE(m.bits_match) << "polish in " << name << " on " << t.name;
      for (const target::case_cost& c : m.cases)
        EXPECT_TRUE(c.bits_match) << "polish " << c.host.name << ": " << c.mismatch;
    }
  }
}

std::string target_test_name(const ::testing::TestParamInfo<std::string>& p) {
  std::string n = p.param;
  for (char& c : n)
    if (c == '-') c = '_';
  return n;
}

INSTANTIATE_TEST_SUITE_P(EveryTarget, TargetCost,
                         ::testing::Values("cortex-m0plus", "cortex-m3", "cortex-m4f", "cortex-m7"),
                         target_test_name);

TEST(TargetCostRepeatability, TheSameStepCountsTheSameTwice) {
  const target::toolchain tools = target::find_toolchain();
  const scenario sc = builtin("quadcopter_rate.json");
  const target::target_spec& t = target::find_target("cortex-m4f");
  const target::measurement a = target::measure_step(sc, parse_scalar_name("q15.16"), t, tools);
  const target::measurement b = target::measure_step(sc, parse_scalar_name("q15.16"), t, tools);
  ASSERT_EQ(a.cases.size(), b.cases.size());
  for (std::size_t i = 0; i < a.cases.size(); ++i) {
    EXPECT_EQ(a.cases[i].instructions, b.cases[i].instructions) << a.cases[i].host.name;
    EXPECT_EQ(a.cases[i].mnemonics, b.cases[i].mnemonics);
    EXPECT_EQ(a.cases[i].functions, b.cases[i].functions);
  }
  EXPECT_EQ(a.size.code_bytes, b.size.code_bytes);
}

// Measurements on several threads (qmpc check --remedies --target, qmpc recommend) each compile
// and run in a directory of their own: the same counts as one after another, each remedy's its
// own (two-sided rows sweep fewer rows than the seed).
TEST(TargetCostRepeatability, RemediesMeasuredOnTwoThreadsCountAsOnOne) {
  const target::toolchain tools = target::find_toolchain();
  const scenario sc = builtin("double_integrator_constrained.json");
  const target::target_spec& t = target::find_target("cortex-m4f");
  std::vector<verify::remedy> remedies;
  for (const verify::remedy& r : verify::default_remedies(sc))
    if (r.name == "seed" || r.name == "two-sided rows" || r.name == "relaxation 1.5")
      remedies.push_back(r);
  ASSERT_EQ(remedies.size(), 3U);
  verify::check_settings settings;
  settings.scalars = {"q15.16"};
  const std::vector<verify::remedy_result> checked =
      verify::compare_remedies(sc, settings, remedies, 1);
  std::vector<verify::remedy_result> one = checked, two = checked;
  target::measure_remedies(sc, one, parse_scalar_name("q15.16"), t, tools, 1);
  target::measure_remedies(sc, two, parse_scalar_name("q15.16"), t, tools, 2);
  for (std::size_t i = 0; i < remedies.size(); ++i) {
    ASSERT_TRUE(one[i].cost && two[i].cost) << remedies[i].name;
    EXPECT_TRUE(one[i].cost->bits_match && two[i].cost->bits_match) << remedies[i].name;
    EXPECT_GT(one[i].cost->instructions, 0U) << remedies[i].name;
    EXPECT_EQ(one[i].cost->instructions, two[i].cost->instructions) << remedies[i].name;
    EXPECT_EQ(one[i].cost->modelled_cycles, two[i].cost->modelled_cycles) << remedies[i].name;
    EXPECT_EQ(one[i].cost->clock_mhz, 168) << remedies[i].name; // the M4F's typical clock
    EXPECT_DOUBLE_EQ(one[i].cost->step_us, one[i].cost->modelled_cycles / 168) << remedies[i].name;
  }
  EXPECT_NE(one[0].cost->instructions, one[1].cost->instructions);
  EXPECT_NE(one[1].cost->instructions, one[2].cost->instructions);
  EXPECT_NE(one[0].cost->instructions, one[2].cost->instructions);
}

// Code beside the step (a function it never runs) moves its counts by less than the gate's 3%.
TEST(TargetCostRepeatability, UnrelatedCodeMovesTheCountsByLessThanTheTolerance) {
  const target::toolchain tools = target::find_toolchain();
  const scenario sc = builtin("quadcopter_rate.json");
  const target::target_spec& t = target::find_target("cortex-m3");
  target::measure_options o;
  o.extra_flags = {"-DQMPC_MEASURE_UNRELATED_CODE"};
  const target::measurement a = target::measure_step(sc, parse_scalar_name("f32"), t, tools);
  const target::measurement b = target::measure_step(sc, parse_scalar_name("f32"), t, tools, o);
  ASSERT_EQ(a.cases.size(), b.cases.size());
  EXPECT_TRUE(b.bits_match);
  for (std::size_t i = 0; i < a.cases.size(); ++i) {
    const auto x = static_cast<double>(a.cases[i].instructions);
    const auto y = static_cast<double>(b.cases[i].instructions);
    EXPECT_LE(std::fabs(x - y), 0.03 * x) << a.cases[i].host.name << ": " << x << " -> " << y;
  }
}

// The comparison can fail: contraction of a*b+c into fused multiply-adds on the M4F's FPU
// changes the float step's bits, and the measurement says where.
TEST(TargetCostNegativeControl, ContractionOnTheTargetIsCaught) {
  const target::toolchain tools = target::find_toolchain();
  const scenario sc = builtin("quadcopter_rate.json");
  target::measure_options o;
  o.extra_flags = {"-ffp-contract=fast"};
  const target::measurement m = target::measure_step(sc, parse_scalar_name("f32"),
                                                     target::find_target("cortex-m4f"), tools, o);
  EXPECT_FALSE(m.bits_match);
  bool said = false;
  for (const target::case_cost& c : m.cases)
    if (!c.bits_match) said = said || c.mismatch.find("on the target") != std::string::npos;
  EXPECT_TRUE(said);
}

// With a target in its config the gate measures the step there: more sweeps are a regression
// of the instruction count, named; a representation a target does not run gets a note.
TEST(TargetCostInTheGate, MoreSweepsAreARegressionOfTheInstructions) {
  namespace gate = reports::gate;
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(QMPC_TEST_TMP) / ("target_gate_" + std::to_string(getpid()));
  fs::create_directories(dir);
  std::ifstream in(std::string(QMPC_SCENARIO_DIR) + "/double_integrator_constrained.json");
  nlohmann::json doc = nlohmann::json::parse(in);
  const auto write = [&](int sweeps) {
    doc["solver"]["max_sweeps"] = sweeps;
    std::ofstream(dir / "di.json") << doc.dump(2);
    return (dir / "di.json").string();
  };
  gate::config cfg;
  cfg.scalars = {"q15.16", "f16"};
  cfg.target = "cortex-m3";
  const gate::measurement before = gate::measure({write(40)}, cfg, 1);
  const auto& reps = before.scenarios.at(0).representations;
  ASSERT_EQ(reps.size(), 2U);
  EXPECT_GT(reps[0].metrics.at("target_instructions_max"), 0.0);
  EXPECT_EQ(reps[0].metrics.at("target_bits_match"), 1.0);
  EXPECT_EQ(reps[1].metrics.count("target_instructions_max"), 0U) << "f16 runs on no Cortex-M";
  ASSERT_FALSE(before.scenarios.at(0).notes.empty());
  EXPECT_NE(before.scenarios.at(0).notes.back().find("f16"), std::string::npos);
  // the same again: unchanged; 80 sweeps: the instructions regress (when the budget binds)
  EXPECT_TRUE(gate::compare(before, gate::measure({write(40)}, cfg, 1), cfg).passed());
  const gate::result r = gate::compare(before, gate::measure({write(80)}, cfg, 1), cfg);
  bool named = false;
  for (const gate::finding& f : r.findings)
    if (f.metric == "target_instructions_max" && f.representation == "q15.16")
      named = f.what == gate::outcome::regressed && f.fails;
  EXPECT_TRUE(named) << gate::to_text(r);
  fs::remove_all(dir);
}

// The recommendation on a small problem, the constrained Wang example with an envelope for its
// reference and two Monte-Carlo samples (a budget's checks and the measurements run on two
// threads): every candidate that runs is measured in its own representation and computes the
// host's bits, and is judged on the samples too; the fitting ones come first, cheapest first;
// what fits is accurate and within the period; the summary names the first of them.
TEST(TargetRecommend, RanksMeasuredCandidatesAndSaysWhy) {
  nlohmann::json doc;
  std::ifstream(std::string(QMPC_SCENARIO_DIR) + "/wang_example_1_2_constrained.json") >> doc;
  doc["envelope"] = {{"reference", {{"min", {0.5}}, {"max", {1.5}}}}};
  const scenario sc = parse_scenario(doc.dump(), "wang_envelope.json");
  ASSERT_TRUE(sc.envelope);
  target::recommend_settings st;
  st.target = "cortex-m4f";
  st.monte_carlo = 2;
  st.threads = 2;
  const target::recommendation r = target::recommend(sc, st);
  ASSERT_FALSE(r.candidates.empty());
  EXPECT_EQ(r.monte_carlo, 2);
  bool seen_unfit = false;
  double last = 0;
  for (const target::candidate& k : r.candidates) {
    EXPECT_GE(k.mc_worst_move_error, 0) << k.scalar; // judged on the samples too
    if (k.cost) {
      EXPECT_TRUE(k.cost->bits_match) << k.scalar;
      EXPECT_EQ(k.cost->representation, parse_scalar_name(k.scalar).canonical_name());
    }
    EXPECT_EQ(k.fits, k.accurate && k.cost && k.cost->bits_match && k.period_share <= 1)
        << k.scalar;
    if (k.fits) {
      EXPECT_FALSE(seen_unfit) << "a fitting candidate after one that does not fit: " << k.scalar;
      EXPECT_GE(k.modelled_cycles, last) << k.scalar;
      last = k.modelled_cycles;
      EXPECT_LE(k.worst_move_error, st.accuracy);
    } else {
      seen_unfit = true;
    }
  }
  if (r.candidates.front().fits) {
    EXPECT_EQ(r.summary.rfind("Recommended: " + r.candidates.front().scalar, 0), 0U) << r.summary;
  } else {
    EXPECT_EQ(r.summary.rfind("Nothing meets", 0), 0U) << r.summary;
  }
  EXPECT_EQ(target::to_json(r).at("candidates").size(), r.candidates.size());
}

} // namespace
} // namespace qmpc::test
