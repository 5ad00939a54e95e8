#pragma once
// Runs the qmpc program in-process, as main() would, and captures what it prints.

#include "app.hpp"

#include <sstream>
#include <string>
#include <vector>

namespace qmpc::test {

struct outcome {
  int code;
  std::string out, err;
};

/// run_app on the arguments (without the program name).
inline outcome run_qmpc(std::vector<std::string> args) {
  args.insert(args.begin(), "qmpc");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  std::ostringstream out;
  std::ostringstream err;
  const int code = cli::run_app(static_cast<int>(argv.size()), argv.data(), out, err);
  return {code, out.str(), err.str()};
}

} // namespace qmpc::test
