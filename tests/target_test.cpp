// The controller for a target, on the host: the export holds the host's rounded data bit for bit
// and refuses what a target cannot run; the cycle model classifies what QEMU prints.

#include "qmpc_test_paths.hpp"

#include <qmpc/core/controller.hpp>
#include <qmpc/target/cycle_model.hpp>
#include <qmpc/target/export.hpp>

#include <gtest/gtest.h>

#include <bit>
#include <cstdlib>
#include <regex>
#include <string>

namespace qmpc::test {
namespace {

scenario builtin(const std::string& name) {
  return load_scenario(std::string(QMPC_SCENARIO_DIR) + "/" + name);
}

/// The values of each array the header defines, read back from its text on its own terms: a
/// hexadecimal float literal through strtod, raw(N) and raw(N - 1) as integers.
std::map<std::string, std::vector<std::int64_t>> arrays_in(const std::string& header,
                                                           const scalar_spec& spec) {
  std::map<std::string, std::vector<std::int64_t>> out;
  const std::regex def(R"(inline constexpr scalar (\w+)\[(\d+)\] = \{([^}]*)\};)");
  const std::regex value(R"(raw\((-?\d+)( - 1)?\)|(-?0x[0-9a-fp.+-]+)f?)");
  for (auto it = std::sregex_iterator(header.begin(), header.end(), def);
       it != std::sregex_iterator(); ++it) {
    const std::string body = (*it)[3];
    std::vector<std::int64_t>& v = out[(*it)[1]];
    for (auto m = std::sregex_iterator(body.begin(), body.end(), value);
         m != std::sregex_iterator(); ++m) {
      if ((*m)[1].matched) {
        v.push_back(std::stoll((*m)[1]) - ((*m)[2].matched ? 1 : 0));
      } else if (spec.kind == scalar_spec::family::f32) {
        v.push_back(std::bit_cast<std::uint32_t>(std::strtof((*m)[3].str().c_str(), nullptr)));
      } else {
        v.push_back(std::bit_cast<std::int64_t>(std::strtod((*m)[3].str().c_str(), nullptr)));
      }
    }
    EXPECT_EQ(v.size(), std::stoul((*it)[2])) << (*it)[1];
  }
  return out;
}

TEST(TargetExport, TheHeaderHoldsTheHostsRoundedData) {
  const scenario sc = builtin("quadcopter_rate.json");
  const controller_offline off = prepare_controller(sc.problem);
  for (const std::string name : {"q15.16", "f32", "f64", "q7.8:floor:wrap", "q0.15"}) {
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
  }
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

} // namespace
} // namespace qmpc::test
