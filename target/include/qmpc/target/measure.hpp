#pragma once
// The cost of one controller step on a Cortex-M target, measured: the exported step compiled
// with Debian's arm-none-eabi-g++ for the target's FPU, run in qemu-system-arm from states the
// host recorded in its own closed loop, its instructions counted exactly by qmpc's QEMU plugin
// between two markers. The target's answer (dU and lambda as raw bits) must equal the host's.

#include <qmpc/core/scenario.hpp>
#include <qmpc/numerics/scalar_names.hpp>
#include <qmpc/target/cycle_model.hpp>
#include <qmpc/verify/remedies.hpp>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace qmpc::target {

/// A missing tool (cross compiler, QEMU, the plugin or runtime qmpc builds), said with what to
/// install; or a target build or run that failed, with its output.
class toolchain_error : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

/// A microcontroller qmpc measures on.
struct target_spec {
  std::string name;               ///< cortex-m0plus, cortex-m3, cortex-m4f, cortex-m7
  std::vector<std::string> flags; ///< the compiler's -mcpu/-mfpu/-mfloat-abi
  std::string machine;            ///< the QEMU board that runs it
  core_model core;                ///< the cycle model
  bool single_fpu = false;        ///< float in hardware
  bool double_fpu = false;        ///< double in hardware
  double typical_clock_mhz = 100; ///< the clock of a typical part (recommend's default)
};

/// The four targets, in order of capability.
const std::vector<target_spec>& targets();
/// Their names, comma-separated, for messages and help texts.
std::string target_names();
/// "cortex-m0plus 48 MHz, ...": each target's typical clock, for help texts.
std::string typical_clocks();
/// The target of that name; throws std::invalid_argument listing the names.
const target_spec& find_target(const std::string& name);
/// The clock a modelled time is at: the one asked for, else the target's typical clock. Throws
/// std::invalid_argument for a clock not above 0.
double clock_mhz_of(const target_spec& target, std::optional<double> asked);
/// A step's modelled time in microseconds: its modelled cycles at the clock.
inline double modelled_us(double cycles, double clock_mhz) { return cycles / clock_mhz; }

/// Where the tools are: found on PATH, the plugin and runtime next to the program (installed)
/// or in the build tree.
struct toolchain {
  std::string cxx, cc, nm, qemu; ///< cc links (the step needs no libstdc++)
  std::string target_dir;        ///< qmpc_qemu_count.so, qmpc_rt.h, <target>/libqmpc_rt.a and .ld
  std::string cxx_version, qemu_version;
};
/// Throws toolchain_error naming what is missing and the Debian packages that provide it.
toolchain find_toolchain();

/// A step measured at a state the host recorded: the closed loop's step `step`.
struct step_case {
  std::string name; ///< "unconstrained", "constrained", "most sweeps" (the most that the target's
                    ///< step computes; joined when one step is several)
  int step = 0;
  std::string status; ///< the host's
  int sweeps = 0;
  int computed_sweeps = 0; ///< the sweeps the target's step computes (step_record::computed_sweeps)
  std::vector<std::int64_t> xm_prev, u_prev, lambda_before, xm, r; ///< raw, the step's input
  /// raw, the host's answer: dU's first p entries (the moves applied: all the exported step
  /// computes of dU) and lambda
  std::vector<std::int64_t> dU, lambda;
};

/// The cases of a closed loop of the scenario in the representation (its steps, from its start).
std::vector<step_case> recorded_cases(const scenario& sc, const scalar_spec& spec);

struct case_cost {
  step_case host;
  std::uint64_t instructions = 0;
  std::map<std::string, std::uint64_t> mnemonics; ///< executed instructions by mnemonic
  std::map<std::string, std::uint64_t> functions; ///< executed instructions by function
  std::map<std::string, std::uint64_t> classes;   ///< by instruction class (cycle_model.hpp)
  double modelled_cycles = 0;                     ///< a model, not a measurement
  bool bits_match = false;
  std::string mismatch; ///< where the target's answer first differs from the host's
};

struct footprint {
  std::uint64_t code_bytes = 0;      ///< every function the measured steps executed
  std::uint64_t data_bytes = 0;      ///< the offline data (constant arrays, in flash)
  std::uint64_t workspace_bytes = 0; ///< the controller's state and buffers (RAM)
  std::map<std::string, std::uint64_t> code_by_function;
  /// Allocation linked into the program (malloc, free, _sbrk, operator new): none expected.
  std::vector<std::string> heap_symbols;
};

struct measurement {
  std::string target;
  std::string representation;
  std::vector<case_cost> cases;
  footprint size;
  bool bits_match = false; ///< every case
  std::string compiler, qemu;
  double seconds = 0; ///< wall time of build and run
};

struct measure_options {
  std::optional<int> max_sweeps; ///< instead of the scenario's budget
  std::optional<bool> warm_start;
  /// Compiler flags for the target build after qmpc's own, e.g. -ffp-contract=fast to see
  /// what contraction changes (the bit comparison then fails where it does).
  std::vector<std::string> extra_flags;
};

/// Measures the scenario's step in the representation on the target. Throws toolchain_error,
/// export_error or format_range_error.
measurement measure_step(const scenario& sc, const scalar_spec& spec, const target_spec& target,
                         const toolchain& tools, const measure_options& options = {});

/// Every number of the measurement.
nlohmann::json to_json(const measurement& m);

/// Each remedy's step measured on the target in the representation: the instructions of its
/// closed loop's step with the most sweeps (what qmpc check --remedies --target and qmpc report
/// --remedies --target show). The remedies are measured on `threads` threads (each measurement
/// compiles and runs in a scratch directory of its own); the results do not depend on it. The
/// modelled time is at `clock_mhz` (default: the target's typical clock).
void measure_remedies(const scenario& sc, std::vector<verify::remedy_result>& results,
                      const scalar_spec& spec, const target_spec& target, const toolchain& tools,
                      int threads = 1, std::optional<double> clock_mhz = std::nullopt);

} // namespace qmpc::target
