#pragma once
// Modelled cycles: the executed instructions, by class, weighted with the cycle counts of ARM's
// Technical Reference Manuals (Cortex-M0+, M3, M4 instruction timing tables). Always a model:
// zero wait states, no stalls, taken branches at their pipeline refill, the register count of
// load/store multiple and push/pop taken as four. The Cortex-M7 is dual-issue and has no public
// table: its figure is rougher still (one instruction per cycle, long operations at their
// latency).

#include <cstdint>
#include <map>
#include <string>

namespace qmpc::target {

enum class core_model : std::uint8_t { m0plus, m3, m4, m7 };

enum class instruction_class : std::uint8_t {
  alu,             ///< integer data processing, moves, compares, IT
  multiply,        ///< 32-bit result (MUL, MLA, MLS)
  long_multiply,   ///< 64-bit result (SMULL, UMULL, SMLAL, UMLAL)
  divide,          ///< SDIV, UDIV
  load,            ///< LDR and its sizes
  store,           ///< STR and its sizes
  load_store_many, ///< LDM, STM, PUSH, POP
  branch,          ///< B, BL, BX, BLX, CBZ, CBNZ, TBB, TBH
  fp_arith,        ///< VADD, VSUB, VMUL, VNMUL, VNEG, VABS, VCMP
  fp_fused,        ///< VFMA, VFMS, VMLA, VMLS (multiply-accumulate)
  fp_divide,       ///< VDIV, VSQRT
  fp_load_store,   ///< VLDR, VSTR, VLDM, VSTM, VPUSH, VPOP
  fp_move,         ///< VMOV, VMRS, VMSR, VCVT
  other
};

const char* to_string(instruction_class c);
const char* to_string(core_model m);

/// The class of a mnemonic as QEMU's disassembler prints it ("ldr.w", "vmul.f32", "addeq").
instruction_class classify(const std::string& mnemonic);

/// Modelled cycles of one instruction of the class on the core (double precision where the
/// mnemonic says .f64).
double cycles_of(core_model core, instruction_class c, bool double_precision);

/// The modelled cycles of an instruction histogram.
double modelled_cycles(core_model core, const std::map<std::string, std::uint64_t>& mnemonics);

/// Instructions by class.
std::map<std::string, std::uint64_t>
by_class(const std::map<std::string, std::uint64_t>& mnemonics);

} // namespace qmpc::target
