#pragma once
// A directory of its own for the running test, empty: under the build's test directory, named by
// the suite's prefix, the test and the process (ctest runs the cases of a program in parallel).

#include "qmpc_test_paths.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include <unistd.h>

namespace qmpc::test {

inline std::filesystem::path fresh_test_dir(const std::string& prefix) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::filesystem::path dir =
      std::filesystem::path(QMPC_TEST_TMP) /
      (prefix + "_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

} // namespace qmpc::test
