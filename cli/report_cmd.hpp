#pragma once
// `qmpc report` and `qmpc merge`: computing a report (or one part of it) and writing the report
// directory.

#include <qmpc/reports/report.hpp>

#include <optional>
#include <ostream>
#include <string>
#include <vector>

namespace qmpc::cli {

struct report_request {
  std::vector<std::string> scenarios;
  reports::report_settings settings;
  std::string shard; ///< "K/N", or empty for the whole report
  std::string out;   ///< report directory, or the part's file with a shard
  bool no_precision_sweep = false;
  int sweep_word = 32; ///< the precision sweep runs every split of a word of this many bits
  double max_work = 0; ///< refuse to start above this many multiply-accumulates (0: no cap)
  /// With a target: each scenario's recommendation (qmpc recommend) is its first section.
  std::string target;
  bool remedies = false; ///< each scenario's remedies side by side (verify/remedies.hpp)
  std::optional<double> clock_mhz;
  double rate_hz = 250;
};

/// Runs `qmpc report`: scenario warnings go to `err`, and the work estimate and a progress bar
/// too when `progress` (err is a terminal); a part given as "-" goes to `out`. Returns the path
/// written.
std::string run_report(report_request request, std::ostream& out, std::ostream& err, bool progress);

/// Runs `qmpc merge`: parts in, report directory out. Returns the path written.
std::string run_merge(const std::vector<std::string>& parts, const std::string& out);

} // namespace qmpc::cli
