#pragma once
// Running a tool (the cross compiler, QEMU, nm) and collecting what it prints.

#include <string>
#include <vector>

namespace qmpc::target {

struct process_result {
  int exit_code = -1; ///< the program's exit code; 128 + signal when a signal ended it
  std::string output; ///< standard output and standard error, interleaved
};

/// Runs argv[0] (a path) with the arguments, without a shell; kills it after timeout_seconds.
/// Throws toolchain_error when it cannot be started.
process_result run_process(const std::vector<std::string>& argv, int timeout_seconds = 300);

} // namespace qmpc::target
