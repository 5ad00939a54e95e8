// The cycle model (cycle_model.hpp). Cycle counts per class, from the instruction timing tables
// of ARM's Technical Reference Manuals; where the manual gives a range, the upper end (a long
// multiply on the M3: 3-5, a divide: 2-12), and a branch at 1 + P with P = 1 (the refill is 1
// to 3 cycles, and a conditional branch not taken costs 1). Zero wait states.

#include <qmpc/target/cycle_model.hpp>

#include <array>
#include <string_view>

namespace qmpc::target {
namespace {

bool starts_with(std::string_view s, std::string_view prefix) {
  return s.substr(0, prefix.size()) == prefix;
}

bool is_condition(std::string_view c) {
  constexpr std::array<std::string_view, 16> codes = {"eq", "ne", "cs", "hs", "cc", "lo",
                                                      "mi", "pl", "vs", "vc", "hi", "ls",
                                                      "ge", "lt", "gt", "le"};
  for (const auto code : codes)
    if (c == code) return true;
  return c == "al";
}

bool is_branch(std::string_view m) {
  for (const std::string_view b : {"b", "bl", "blx", "bx", "cbz", "cbnz", "tbb", "tbh"})
    if (m == b) return true;
  // a conditional branch: b<cond> (bic, bfi, bfc are data processing)
  return m.size() == 3 && m[0] == 'b' && is_condition(m.substr(1));
}

instruction_class classify_fp(std::string_view m) {
  for (const std::string_view p : {"vldr", "vstr", "vldm", "vstm", "vpush", "vpop"})
    if (starts_with(m, p)) return instruction_class::fp_load_store;
  for (const std::string_view p : {"vdiv", "vsqrt"})
    if (starts_with(m, p)) return instruction_class::fp_divide;
  for (const std::string_view p :
       {"vfma", "vfms", "vfnma", "vfnms", "vmla", "vmls", "vnmla", "vnmls"})
    if (starts_with(m, p)) return instruction_class::fp_fused;
  for (const std::string_view p : {"vmov", "vmrs", "vmsr", "vcvt"})
    if (starts_with(m, p)) return instruction_class::fp_move;
  for (const std::string_view p :
       {"vadd", "vsub", "vmul", "vnmul", "vneg", "vabs", "vcmp", "vmax", "vmin", "vsel", "vrint"})
    if (starts_with(m, p)) return instruction_class::fp_arith;
  return instruction_class::other;
}

} // namespace

const char* to_string(instruction_class c) {
  switch (c) {
  case instruction_class::alu: return "integer ALU";
  case instruction_class::multiply: return "multiply";
  case instruction_class::long_multiply: return "long multiply";
  case instruction_class::divide: return "divide";
  case instruction_class::load: return "load";
  case instruction_class::store: return "store";
  case instruction_class::load_store_many: return "load/store multiple";
  case instruction_class::branch: return "branch";
  case instruction_class::fp_arith: return "FPU arithmetic";
  case instruction_class::fp_fused: return "FPU multiply-accumulate";
  case instruction_class::fp_divide: return "FPU divide/sqrt";
  case instruction_class::fp_load_store: return "FPU load/store";
  case instruction_class::fp_move: return "FPU move/convert";
  case instruction_class::other: return "other";
  }
  return "?";
}

const char* to_string(core_model m) {
  switch (m) {
  case core_model::m0plus: return "Cortex-M0+";
  case core_model::m3: return "Cortex-M3";
  case core_model::m4: return "Cortex-M4";
  case core_model::m7: return "Cortex-M7";
  }
  return "?";
}

instruction_class classify(const std::string& mnemonic) {
  std::string_view m = mnemonic;
  for (const std::string_view q : {".w", ".n"})
    if (m.size() > q.size() && m.substr(m.size() - q.size()) == q) m.remove_suffix(q.size());
  if (m.empty()) return instruction_class::other;
  if (m[0] == 'v') return classify_fp(m);
  if (is_branch(m)) return instruction_class::branch;
  for (const std::string_view p : {"ldm", "stm", "push", "pop"})
    if (starts_with(m, p)) return instruction_class::load_store_many;
  if (starts_with(m, "ldr")) return instruction_class::load;
  if (starts_with(m, "str")) return instruction_class::store;
  for (const std::string_view p : {"smull", "umull", "smlal", "umlal"})
    if (starts_with(m, p)) return instruction_class::long_multiply;
  for (const std::string_view p : {"mul", "mla", "mls", "smul", "smla"})
    if (starts_with(m, p)) return instruction_class::multiply;
  if (starts_with(m, "sdiv") || starts_with(m, "udiv")) return instruction_class::divide;
  for (const std::string_view p : {"svc", "bkpt", "udf", "wfi", "wfe"})
    if (starts_with(m, p)) return instruction_class::other;
  return instruction_class::alu;
}

double cycles_of(core_model core, instruction_class c, bool double_precision) {
  using ic = instruction_class;
  constexpr double many = 1 + 4; // LDM/STM/PUSH/POP: 1 + N, N taken as 4
  switch (core) {
  case core_model::m0plus: // Cortex-M0+ TRM, with the single-cycle multiplier
    switch (c) {
    case ic::load:
    case ic::store:
    case ic::branch: return 2;
    case ic::load_store_many: return many;
    default: return 1;
    }
  case core_model::m3: // Cortex-M3 TRM, table 18-1
    switch (c) {
    case ic::long_multiply: return 5;
    case ic::divide: return 12;
    case ic::load:
    case ic::store:
    case ic::branch: return 2;
    case ic::load_store_many: return many;
    default: return 1;
    }
  case core_model::m4: // Cortex-M4 TRM, tables 3-1 and 7-1
    switch (c) {
    case ic::divide: return 12;
    case ic::load:
    case ic::store:
    case ic::branch:
    case ic::fp_load_store: return 2;
    case ic::load_store_many: return many;
    case ic::fp_fused: return 3;
    case ic::fp_divide: return 14;
    default: return 1;
    }
  case core_model::m7: // no public table: one instruction per cycle, long ones at their latency
    switch (c) {
    case ic::divide: return 12;
    case ic::fp_divide: return double_precision ? 30 : 14;
    case ic::load_store_many: return many;
    default: return 1;
    }
  }
  return 1;
}

double modelled_cycles(core_model core, const std::map<std::string, std::uint64_t>& mnemonics) {
  double total = 0;
  for (const auto& [m, n] : mnemonics)
    total +=
        static_cast<double>(n) * cycles_of(core, classify(m), m.find(".f64") != std::string::npos);
  return total;
}

std::map<std::string, std::uint64_t>
by_class(const std::map<std::string, std::uint64_t>& mnemonics) {
  std::map<std::string, std::uint64_t> out;
  for (const auto& [m, n] : mnemonics) out[to_string(classify(m))] += n;
  return out;
}

} // namespace qmpc::target
