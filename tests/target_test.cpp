// The controller for a target, on the host: the export holds the host's rounded data bit for bit
// and refuses what a target cannot run; the cycle model classifies what QEMU prints.

#include "qmpc_test_paths.hpp"
#include "support/run_app.hpp"
#include "support/test_dir.hpp"

#include <qmpc/core/controller.hpp>
#include <qmpc/target/cycle_model.hpp>
#include <qmpc/target/export.hpp>
#include <qmpc/target/measure.hpp>
#include <qmpc/target/recommend.hpp>
#include <qmpc/verify/work.hpp>

#include <gtest/gtest.h>

#include <bit>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace qmpc::test {
namespace {

scenario builtin(const std::string& name) {
  return load_scenario(std::string(QMPC_SCENARIO_DIR) + "/" + name);
}

/// The values of each array the header defines, read back from its text on its own terms: a
/// hexadecimal float literal through strtod, raw(N) and raw(N - 1) as integers. (By hand, not
/// with std::regex, whose matcher recurses once per character of an array.)
std::map<std::string, std::vector<std::int64_t>> arrays_in(const std::string& header,
                                                           const scalar_spec& spec) {
  std::map<std::string, std::vector<std::int64_t>> out;
  const std::string intro = "inline constexpr scalar ";
  for (std::size_t at = header.find(intro); at != std::string::npos;
       at = header.find(intro, at + 1)) {
    const std::size_t name_end = header.find('[', at);
    const std::size_t open = header.find('{', at);
    const std::size_t close = header.find("};", at);
    if (name_end == std::string::npos || open == std::string::npos || close == std::string::npos ||
        header.find('\n', at) < name_end)
      continue; // not an array (the tolerance)
    const std::string name = header.substr(at + intro.size(), name_end - at - intro.size());
    const std::size_t count = std::stoul(header.substr(name_end + 1));
    std::vector<std::int64_t>& v = out[name];
    std::istringstream body(header.substr(open + 1, close - open - 1));
    for (std::string item; std::getline(body, item, ',');) {
      item.erase(0, item.find_first_not_of(" \n"));
      if (item.rfind("raw(", 0) == 0) {
        v.push_back(std::stoll(item.substr(4)) - (item.find(" - 1)") != std::string::npos ? 1 : 0));
      } else if (spec.kind == scalar_spec::family::f32) {
        v.push_back(std::bit_cast<std::uint32_t>(std::strtof(item.c_str(), nullptr)));
      } else {
        v.push_back(std::bit_cast<std::int64_t>(std::strtod(item.c_str(), nullptr)));
      }
    }
    EXPECT_EQ(v.size(), count) << name;
  }
  return out;
}

TEST(TargetExport, TheHeaderHoldsTheHostsRoundedData) {
  const scenario sc = builtin("quadcopter_rate.json");
  const controller_offline off = prepare_controller(sc.problem);
  for (const std::string name : {"q15.16", "f32", "f64", "q7.8:floor:wrap", "q9.6:even"}) {
    const scalar_spec spec = parse_scalar_name(name);
    const auto runner = verify::make_runner(spec, off, {false, false});
    const verify::controller_image image = runner->image();
    const std::vector<target::export_file> files = target::export_controller(sc, spec);
    ASSERT_EQ(files.front().path, "qmpc_controller.hpp");
    const auto arrays = arrays_in(files.front().content, spec);
    std::size_t compared = 0;
    for (const verify::raw_array& a : image.data) {
      if (a.bits.empty()) continue;
      ASSERT_TRUE(arrays.count(a.name) == 1) << name << ": " << a.name << " missing";
      EXPECT_EQ(arrays.at(a.name), a.bits) << name << ": " << a.name;
      ++compared;
    }
    EXPECT_EQ(compared, arrays.size()) << name;
    EXPECT_NE(files.front().content.find("representation = \"" + spec.canonical_name() + "\""),
              std::string::npos);
    EXPECT_EQ(files.size(), target::portable_headers().size() + 2) << "header, portable, README";
    // the step computes the applied moves only (TargetCases and the cost tests hold its bits)
    EXPECT_NE(files.front().content.find("/* dU_entries: the moves the controller applies */ p}"),
              std::string::npos)
        << name;
  }
}

// Two-sided rows: the header holds the pairs' dual Hessian, the pairs and, where the polish reads
// it, T; without the polish T stays on the host (the step reads the pairs' alone). A controller
// without them runs the step that leaves their code out.
TEST(TargetExport, TwoSidedRowsShipThePairsDualHessian) {
  const auto header = [](bool two_sided, int polish_rounds) {
    scenario sc = builtin("quadcopter_rate.json");
    sc.problem.solver.two_sided = two_sided;
    sc.problem.solver.polish_rounds = polish_rounds;
    sc.problem.solver.kkt_tolerance = 1e-2;
    return target::export_controller(sc, parse_scalar_name("q15.16")).front().content;
  };
  const std::string seed = header(false, 0), two = header(true, 0), polished = header(true, 50);
  const auto has = [](const std::string& h, const std::string& what) {
    return h.find(what) != std::string::npos;
  };
  EXPECT_TRUE(has(seed, "scalar Tdual[1296]"));
  EXPECT_FALSE(has(seed, "pair_T["));
  EXPECT_TRUE(has(seed, "rows = qmpc::step_rows::seed_only"));
  EXPECT_TRUE(has(two, "scalar pair_T[324]"));
  EXPECT_TRUE(has(two, "pair_rows[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 18,"));
  EXPECT_FALSE(has(two, "scalar Tdual["));
  EXPECT_TRUE(has(two, "nullptr, data::neg_diag"));
  EXPECT_TRUE(has(two, "rows = qmpc::step_rows::any"));
  EXPECT_TRUE(has(polished, "scalar Tdual[1296]"));
  EXPECT_TRUE(has(polished, "scalar pair_T[324]"));
}

// The cases that `qmpc cost` measures carry the sweeps the target's step computes: the bare step
// in the typed format (no trace, events not counted), run from each case's recorded state, ends
// its sweeps where the host's record says, and the case "most sweeps" is the first step of the
// loop with the most of them. On the constrained double integrator in q15.16 the first
// constrained step computes fewer sweeps than its budget (a sweep changes no multiplier), and the
// step with the most computes all 40.
TEST(TargetCases, MostSweepsAreTheMostTheTargetComputes) {
  using q = fixed<15, 16>;
  const scenario sc = builtin("double_integrator_constrained.json");
  const std::vector<target::step_case> cases =
      target::recorded_cases(sc, parse_scalar_name("q15.16"));
  controller_data<q> data = make_controller_data<q>(prepare_controller(sc.problem));
  data.solver.dU_entries = data.solver.dims.p; // as the exported step: the applied moves
  hildreth_workspace<q> ws(data.solver.dims);
  const auto values = [](const std::vector<std::int64_t>& raw) {
    std::vector<q> v;
    for (const std::int64_t r : raw) v.push_back(q::from_raw(static_cast<std::int32_t>(r)));
    return v;
  };
  bool fewer = false;
  for (const target::step_case& c : cases) {
    std::vector<q> xm_prev = values(c.xm_prev), u_prev = values(c.u_prev);
    const std::vector<q> lambda = values(c.lambda_before), xm = values(c.xm), r = values(c.r);
    std::vector<q> x(static_cast<std::size_t>(data.solver.dims.nx())), u(u_prev.size()),
        du(u_prev.size());
    for (std::size_t i = 0; i < lambda.size(); ++i)
      ws.lambda(static_cast<Eigen::Index>(i)) = lambda[i];
    const controller_buffers<q> b{ws.buffers(),  x.data(), xm_prev.data(),
                                  u_prev.data(), u.data(), du.data()};
    const controller_outcome<q> o = controller_step(data.view(), b, xm.data(), r.data());
    EXPECT_EQ(o.sweeps, c.sweeps) << c.name;
    EXPECT_EQ(o.computed_sweeps, c.computed_sweeps) << c.name;
    EXPECT_LE(c.computed_sweeps, c.sweeps) << c.name;
    fewer = fewer || c.computed_sweeps < c.sweeps;
    EXPECT_EQ(c.dU.size(), static_cast<std::size_t>(data.solver.dims.p)) << c.name;
    for (std::size_t i = 0; i < c.dU.size(); ++i)
      EXPECT_EQ(ws.dU(static_cast<Eigen::Index>(i)).raw(), c.dU[i]) << c.name << " dU " << i;
  }
  EXPECT_TRUE(fewer) << "no case computed fewer sweeps than its budget";
  ASSERT_FALSE(cases.empty());
  const target::step_case& most = cases.back();
  EXPECT_NE(most.name.find("most sweeps"), std::string::npos);
  for (const target::step_case& c : cases) EXPECT_LE(c.computed_sweeps, most.computed_sweeps);
  EXPECT_EQ(most.computed_sweeps, sc.problem.solver.max_sweeps);
}

TEST(TargetExport, RefusesWhatATargetCannotRun) {
  const scenario sc = builtin("quadcopter_rate.json");
  for (const std::string name : {"f16", "bf16", "mp50", "q31.32", "q15.16:checked"})
    EXPECT_THROW((void)target::export_controller(sc, parse_scalar_name(name)), target::export_error)
        << name;
  // a format too narrow for the data is refused with the entry that does not fit
  EXPECT_THROW((void)target::export_controller(sc, parse_scalar_name("q0.31")), format_range_error);
}

TEST(TargetCycleModel, ClassifiesWhatQemuPrints) {
  using ic = target::instruction_class;
  const std::vector<std::pair<std::string, ic>> cases = {{"ldr", ic::load},
                                                         {"ldr.w", ic::load},
                                                         {"ldrsh", ic::load},
                                                         {"strb", ic::store},
                                                         {"str.w", ic::store},
                                                         {"push", ic::load_store_many},
                                                         {"ldmia.w", ic::load_store_many},
                                                         {"b", ic::branch},
                                                         {"bne", ic::branch},
                                                         {"bl", ic::branch},
                                                         {"cbz", ic::branch},
                                                         {"bic", ic::alu},
                                                         {"bfi", ic::alu},
                                                         {"adds", ic::alu},
                                                         {"itte", ic::alu},
                                                         {"smull", ic::long_multiply},
                                                         {"umlal", ic::long_multiply},
                                                         {"muls", ic::multiply},
                                                         {"mla", ic::multiply},
                                                         {"sdiv", ic::divide},
                                                         {"vmul.f32", ic::fp_arith},
                                                         {"vfma.f32", ic::fp_fused},
                                                         {"vdiv.f64", ic::fp_divide},
                                                         {"vldr", ic::fp_load_store},
                                                         {"vmov", ic::fp_move},
                                                         {"vcvt.s32.f32", ic::fp_move},
                                                         {"svc", ic::other}};
  for (const auto& [m, c] : cases) EXPECT_EQ(target::classify(m), c) << m;
  // by hand, on the M4: 10 ldr (2) + 5 adds (1) + 2 vfma (3) + 1 vdiv (14) = 45
  const std::map<std::string, std::uint64_t> h = {
      {"ldr", 10}, {"adds", 5}, {"vfma.f32", 2}, {"vdiv.f32", 1}};
  EXPECT_DOUBLE_EQ(target::modelled_cycles(target::core_model::m4, h), 45);
  // on the M7 a double divide is dearer than a float one
  EXPECT_GT(target::cycles_of(target::core_model::m7, ic::fp_divide, true),
            target::cycles_of(target::core_model::m7, ic::fp_divide, false));
}

/// Refused: exit 2 and one line holding `what`.
void expect_refused(const std::vector<std::string>& args, const std::string& what) {
  const outcome o = run_qmpc(args);
  EXPECT_EQ(o.code, 2) << args.front() << ": " << o.out;
  EXPECT_EQ(o.err.find('\n'), o.err.size() - 1) << o.err;
  EXPECT_NE(o.err.find(what), std::string::npos) << "expected '" << what << "' in " << o.err;
}

TEST(TargetCommands, BadInputIsOneLineAndExit2) {
  const std::filesystem::path dir = fresh_test_dir("target_commands");
  const std::string sc = std::string(QMPC_SCENARIO_DIR) + "/quadcopter_rate.json";
  const std::string out = (dir / "ctrl").string();
  expect_refused({"export", sc, "--scalar", "f16", "--out", out}, "--scalar: f16: no Cortex-M");
  expect_refused({"export", sc, "--scalar", "q31.32", "--out", out}, "128-bit product");
  expect_refused({"export", sc, "--scalar", "q1.2.3", "--out", out}, "--scalar: ");
  EXPECT_FALSE(std::filesystem::exists(out)) << "nothing written";
  expect_refused({"cost", sc, "--target", "cortex-m9"},
                 "--target: expected one of cortex-m0plus, cortex-m3, cortex-m4f, cortex-m7");
  expect_refused({"cost", (dir / "missing.json").string()}, "missing.json");
  expect_refused({"recommend", sc, "--target", "m4"}, "--target: expected one of");
  // a directory that is not an export is not replaced
  std::filesystem::create_directories(dir / "mine");
  std::ofstream(dir / "mine" / "notes.txt") << "keep me";
  expect_refused({"export", sc, "--out", (dir / "mine").string()},
                 "expected an empty directory or an earlier export");
  EXPECT_TRUE(std::filesystem::exists(dir / "mine" / "notes.txt"));
}

// Without qmpc's target runtime (or the cross compiler, or QEMU) cost and recommend say what is
// missing and exit 2; export needs none of them.
TEST(TargetCommands, WithoutTheToolsTheyExit2) {
  const std::string sc = std::string(QMPC_SCENARIO_DIR) + "/quadcopter_rate.json";
  setenv("QMPC_TARGET_DIR", "/nonexistent-qmpc-target", 1);
  expect_refused({"cost", sc}, "QMPC_TARGET_DIR=/nonexistent-qmpc-target: expected a directory");
  expect_refused({"recommend", sc}, "QMPC_TARGET_DIR=");
  const std::filesystem::path dir = fresh_test_dir("target_no_tools");
  EXPECT_EQ(run_qmpc({"export", sc, "--out", (dir / "c").string()}).code, 0);
  unsetenv("QMPC_TARGET_DIR");
}

TEST(TargetCommands, ExportWritesTheDirectoryAndReplacesAnEarlierExport) {
  const std::filesystem::path dir = fresh_test_dir("target_export");
  const std::string sc = std::string(QMPC_SCENARIO_DIR) + "/quadcopter_rate.json";
  const std::string out = (dir / "ctrl").string();
  ASSERT_EQ(run_qmpc({"export", sc, "--scalar", "f32", "--out", out}).code, 0);
  ASSERT_EQ(run_qmpc({"export", sc, "--scalar", "q15.16", "--out", out}).code, 0);
  std::ifstream in(dir / "ctrl" / "qmpc_controller.hpp");
  const std::string header((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(header.find("representation = \"q15.16\""), std::string::npos);
  for (const target::export_file& f : target::portable_headers())
    EXPECT_TRUE(std::filesystem::is_regular_file(dir / "ctrl" / f.path)) << f.path;
}

// recommend screens f64, f32 and the 48 splits of 16 and 32 bits (one check: 50 representations
// and the reference, 51 loops), then judges at most 6 candidates (f64, f32, two of each word) cold
// and warm, on the scenario and its 8 Monte-Carlo samples, at up to four budgets (the scenario's
// 40, the sweep cap 20000 that bounds the sweeps exact arithmetic needs, 40000 and 80000): 4 x 2
// x 9 checks of 7 loops, 504, and each candidate's loop recorded for the target, 48: 603 loops.
// With --require-proven each cold judgement adds 6 candidates' certified ranges (64 samples and
// a loop each): 24 loops and 1536 QP solves.
TEST(TargetRecommend, ItsBoundCountsEveryBudgetItMayTry) {
  const scenario sc = builtin("quadcopter_rate.json");
  target::recommend_settings st;
  const verify::work_estimate w = target::estimate_recommend(sc, st);
  EXPECT_EQ(w.loops, 603U);
  EXPECT_EQ(w.steps, 603U * 150);
  EXPECT_EQ(w.qps, 0U);
  // the largest budget's warm judgement alone: 9 checks of 6 representations at 80000 sweeps
  verify::check_settings one;
  one.sweep_cap = 1;
  scenario v = sc;
  v.problem.solver.max_sweeps = 80000;
  v.problem.options.warm_start = true;
  EXPECT_GT(w.macs, 9 * verify::estimate_check(v, one, 6).macs + 6 * verify::estimate_loop(v).macs);
  // a recorded loop: 150 steps of 36 x 39 x 80000 + 1053 multiply-accumulates
  EXPECT_EQ(verify::estimate_loop(v).macs, 150 * (36.0 * 39 * 80000 + 1053 + 36 * 36));
  st.require_proven = true;
  const verify::work_estimate proven = target::estimate_recommend(sc, st);
  EXPECT_EQ(proven.loops, 627U);
  EXPECT_EQ(proven.qps, 1536U);
  // without an envelope: no samples and no certificates, 51 + 4 x 2 x (7 + 6) = 155 loops
  scenario bare = sc;
  bare.envelope.reset();
  EXPECT_EQ(target::estimate_recommend(bare, st).loops, 155U);
  // refused before any work, in one line
  const outcome refused = run_qmpc(
      {"recommend", std::string(QMPC_SCENARIO_DIR) + "/quadcopter_rate.json", "--max-work", "1e9"});
  EXPECT_EQ(refused.code, 2);
  EXPECT_EQ(refused.out, "");
  EXPECT_EQ(refused.err.find('\n'), refused.err.size() - 1) << refused.err;
  EXPECT_NE(refused.err.find("qmpc: --max-work: expected at most 1e+09 multiply-accumulates, and "
                             "this run may take at most "),
            std::string::npos)
      << refused.err;
  EXPECT_NE(refused.err.find("in 603 closed loops (90450 steps); lower --monte-carlo or the "
                             "scenario's simulation.steps (its solver.max_sweeps counts only above "
                             "the sweep cap, 20000), or raise --max-work"),
            std::string::npos)
      << refused.err;
}

} // namespace
} // namespace qmpc::test
