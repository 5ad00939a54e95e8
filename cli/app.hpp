#pragma once
// The qmpc program as a function: arguments in, text out, exit code back. main() calls it;
// tests and the fuzz harness call it directly.

#include <ostream>

namespace qmpc::cli {

/// Exit codes: 0 success, 2 bad input or a failed write (one line on err naming the file, the
/// field and what was expected), 128 + N when stopped by signal N (SIGINT: 130, SIGTERM: 143)
/// with nothing written.
inline constexpr int exit_ok = 0;
inline constexpr int exit_bad_input = 2;

/// `err_is_terminal`: show the work estimate and progress bars on err.
int run_app(int argc, char** argv, std::ostream& out, std::ostream& err,
            bool err_is_terminal = false);

} // namespace qmpc::cli
