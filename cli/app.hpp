#pragma once
// The qmpc program as a function: arguments in, text out, exit code back. main() calls it;
// tests and the fuzz harness call it directly.

#include <ostream>

namespace qmpc::cli {

/// Exit codes: 0 success, 2 bad input (one line on err naming the file, the field and what was
/// expected).
inline constexpr int exit_ok = 0;
inline constexpr int exit_bad_input = 2;

int run_app(int argc, char** argv, std::ostream& out, std::ostream& err);

} // namespace qmpc::cli
