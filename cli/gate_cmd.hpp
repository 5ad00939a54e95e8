#pragma once
// `qmpc gate`: measure, compare with the baseline, write the table, JUnit, Markdown and JSON;
// or, with --update-baseline, write the baseline.

#include <ostream>
#include <string>
#include <vector>

namespace qmpc::cli {

struct gate_request {
  std::vector<std::string> scenarios;
  std::string baseline;
  std::string config;
  std::vector<std::string> scalars; ///< overrides the config's
  std::string junit, markdown, json;
  bool update_baseline = false;
  int threads = 0;     ///< 0: one per core
  double max_work = 0; ///< refuse to start above this many multiply-accumulates (0: no cap)
};

/// Exit status 0 when the gate passes (or the baseline was written), 1 when it fails; throws
/// on bad input (the caller prints the one line and exits with 2).
int run_gate(const gate_request& request, std::ostream& out, std::ostream& err, bool progress);

} // namespace qmpc::cli
