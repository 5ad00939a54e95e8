#pragma once
// The target commands: `qmpc export` (the controller for firmware), `qmpc cost` (one
// representation's step measured on a Cortex-M) and `qmpc recommend` (float or fixed point for
// this target, ranked, with reasons).

#include <CLI/CLI.hpp>

#include <optional>
#include <ostream>
#include <string>

namespace qmpc::cli {

class target_commands {
public:
  explicit target_commands(CLI::App& app);
  /// Whether one of them was given (after parsing).
  [[nodiscard]] bool parsed() const;
  [[nodiscard]] std::vector<CLI::App*> subcommands() const { return {export_, cost_, recommend_}; }
  [[nodiscard]] const std::string& scenario_path() const { return scenario_; }
  /// Runs the one given; throws on bad input (the caller prints the one line and exits 2).
  int run(std::ostream& out, std::ostream& err);

private:
  CLI::App* export_ = nullptr;
  CLI::App* cost_ = nullptr;
  CLI::App* recommend_ = nullptr;
  std::string scenario_, scalar_ = "q15.16", out_dir_, target_ = "cortex-m4f", output_;
  std::optional<double> clock_mhz_;
  double rate_hz_ = 250, accuracy_ = 0.01;
  std::optional<int> sweeps_;
  bool warm_ = false, json_ = false;
  int threads_ = 0;
};

} // namespace qmpc::cli
