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

void write_directory_atomically(const std::string& dir,
                                const std::vector<std::pair<std::string, std::string>>& files) {
  namespace fs = std::filesystem;
  fs::path target(dir);
  while (!target.empty() && target.filename().empty()) target = target.parent_path(); // "a/b/"
  if (target.empty()) throw output_error(dir + ": (output): expected a directory path");
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(target, ec);
  const bool exists = fs::exists(st);
  if (exists) {
    if (!fs::is_directory(st))
      throw output_error(dir + ": (output): expected a directory, found a file there");
    if (!fs::is_empty(target, ec) && !fs::exists(target / "report.json", ec))
      throw output_error(dir + ": (output): expected an empty directory or an earlier report "
                               "(no report.json in it; nothing was changed)");
  }
  const fs::path parent = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::random_device rd;
  const std::string stem = ".qmpc-" + target.filename().string() + "." + std::to_string(rd());
  const fs::path tmp = parent / (stem + ".tmp");
  const auto give_up = [&](const std::string& what) {
    std::error_code ignore;
    fs::remove_all(tmp, ignore);
    throw output_error(dir + ": (output): " + what);
  };
  if (!fs::create_directory(tmp, ec))
    give_up("expected a writable location (" + (ec ? ec.message() : std::string("exists")) + ")");
  for (const auto& [name, text] : files) {
    std::ofstream f(tmp / name, std::ios::binary | std::ios::trunc);
    f << text;
    f.flush();
    if (!f) give_up("the write of " + name + " failed (" + std::strerror(errno) + ")");
  }
  if (exists) {
    const fs::path old = parent / (stem + ".old");
    fs::rename(target, old, ec);
    if (ec) give_up("expected a replaceable directory (" + ec.message() + ")");
    fs::rename(tmp, target, ec);
    if (ec) {
      std::error_code ignore;
      fs::rename(old, target, ignore);
      give_up("expected a writable location (" + ec.message() + ")");
    }
    fs::remove_all(old, ec);
  } else {
    fs::rename(tmp, target, ec);
    if (ec) give_up("expected a writable location (" + ec.message() + ")");
  }
}

} // namespace qmpc::cli
