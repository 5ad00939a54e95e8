#pragma once
// The controller for firmware: the real templated step (core/controller_step.hpp) with its
// offline data as constant arrays holding the exact values the host rounded into the type, so
// that a target computes bit for bit what `qmpc check` judged. `qmpc export` writes these files;
// the cost measurement compiles the same files for each Cortex-M target.

#include <qmpc/core/scenario.hpp>
#include <qmpc/numerics/scalar_names.hpp>
#include <qmpc/verify/runner.hpp>

#include <stdexcept>
#include <string>
#include <vector>

namespace qmpc::target {

/// A representation that a microcontroller cannot run as it is (host-only types, 64-bit Q
/// formats, the test-only checked overflow), or data that do not fit it.
class export_error : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

/// A file of an export: its path relative to the output directory and its bytes.
struct export_file {
  std::string path;
  std::string content;
};

/// The C++ type a target runs for the representation, e.g.
/// "qmpc::fixed<15, 16, qmpc::round_nearest, qmpc::saturate>" or "float". Throws export_error
/// (with the reason and what to use instead) for the representations a target cannot run.
std::string target_type(const scalar_spec& spec);

/// A C++ literal of the type holding exactly this raw value: a hexadecimal float literal for
/// f32/f64, `raw_maker(N)` for a Q format (qmpc_controller::data::raw in the header).
std::string value_literal(const scalar_spec& spec, std::int64_t raw,
                          const std::string& raw_maker = "raw");

/// The storage width of a value in bits (16, 32 or 64): what the target prints per value.
int storage_bits(const scalar_spec& spec);

/// A raw value as the target prints it: its storage bits, zero-extended.
std::uint64_t storage_of(const scalar_spec& spec, std::int64_t raw);

/// qmpc_controller.hpp: the data of `image` as constant arrays and the documented entry point
/// (namespace qmpc_controller: struct controller with reset() and step()). `origin` is said in
/// the header's first lines (scenario file and representation).
std::string controller_header(const verify::controller_image& image, const scalar_spec& spec,
                              const std::string& origin);

/// The portable headers the step includes, as qmpc ships them (paths under include/).
std::vector<export_file> portable_headers();

/// Everything `qmpc export` writes for the scenario's controller in the representation:
/// qmpc_controller.hpp, the portable headers under include/, and a README.md. Throws
/// export_error, or format_range_error when the data do not fit the format.
std::vector<export_file> export_controller(const scenario& sc, const scalar_spec& spec);

} // namespace qmpc::target
