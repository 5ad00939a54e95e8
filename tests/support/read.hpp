#pragma once
// The whole content of a file, as the tests compare outputs byte for byte ("" when unreadable).

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace qmpc::test {

inline std::string read(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

} // namespace qmpc::test
