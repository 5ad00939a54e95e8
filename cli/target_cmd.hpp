#pragma once
// The target commands: `qmpc export` (the controller for firmware), `qmpc cost` (one
// representation's step measured on a Cortex-M) and `qmpc recommend` (float or fixed point for
// this target, ranked, with reasons). Their options are declared in app.cpp.

#include <qmpc/target/measure.hpp>

#include <cstdint>
#include <optional>
#include <ostream>
#include <string>

namespace qmpc::cli {

struct target_request {
  enum class command { export_controller, cost, recommend };
  command what = command::cost;
  std::string scenario;
  std::string scalar = "q15.16";
  std::string out_dir; ///< export: the directory (default qmpc-controller)
  std::string target = "cortex-m4f";
  std::string output; ///< cost, recommend: the file instead of stdout
  std::optional<double> clock_mhz;
  double rate_hz = 250;
  double accuracy = 0.01;
  int monte_carlo = 8;
  std::uint64_t seed = 1;
  std::optional<int> sweeps;
  bool warm_start = false;
  bool require_proven = false;
  bool json = false;
  int threads = 0;     ///< 0: one per core
  double max_work = 0; ///< recommend: refuse a run whose bound exceeds this (0: no cap)
};

/// The target of that name; a name no target has is a toolchain_error "--target: expected ...".
const target::target_spec& target_named(const std::string& name);

/// Runs the command; exit status 0, or 1 when the target's answer differs from the host's
/// (cost). Throws on bad input (the caller prints the one line and exits with 2).
int run_target_command(const target_request& request, std::ostream& out, std::ostream& err);

} // namespace qmpc::cli
