#include "output.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

namespace qmpc::cli {

void write_file_atomically(const std::string& path, const std::string& text) {
  const std::filesystem::path target(path);
  if (target.filename().empty())
    throw output_error(path + ": (output): expected a file path, not a directory");
  std::random_device rd;
  const std::filesystem::path tmp = target.parent_path() / (".qmpc-" + target.filename().string() +
                                                            "." + std::to_string(rd()) + ".tmp");
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f)
      throw output_error(path + ": (output): expected a writable location (" +
                         std::strerror(errno) + ")");
    f << text;
    f.flush();
    if (!f) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw output_error(path + ": (output): the write failed (" + std::strerror(errno) + ")");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, target, ec);
  if (ec) {
    std::error_code ignore;
    std::filesystem::remove(tmp, ignore);
    throw output_error(path + ": (output): expected a writable file path (" + ec.message() + ")");
  }
}

} // namespace qmpc::cli
