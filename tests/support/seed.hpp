#pragma once
// Seeds of the randomised tests: fixed by default, overridden by QMPC_TEST_SEED, always printed
// so that a failure can be reproduced.

#include <cstdint>
#include <cstdlib>
#include <functional>
#include <iostream>
#include <string>

namespace qmpc::test {

/// The seed for the test named `name`: QMPC_TEST_SEED if set, else a fixed value derived from
/// the name. Printed as "seed <name> = <value> (reproduce with QMPC_TEST_SEED=<value>)".
inline std::uint64_t test_seed(const std::string& name) {
  std::uint64_t seed = 0x9e3779b97f4a7c15ULL;
  if (const char* env = std::getenv("QMPC_TEST_SEED")) {
    seed = std::strtoull(env, nullptr, 0);
  } else {
    for (const char c : name) seed = (seed ^ static_cast<unsigned char>(c)) * 0x100000001b3ULL;
  }
  std::cout << "seed " << name << " = " << seed << " (reproduce with QMPC_TEST_SEED=" << seed
            << ")\n";
  return seed;
}

} // namespace qmpc::test

namespace qmpc::test {

/// A scalar or format name usable in googletest names and filters ("q15.16:floor" ->
/// "q15_16_floor").
inline std::string test_name(std::string n) {
  for (char& c : n)
    if (c == '.' || c == ':' || c == '-') c = '_';
  return n;
}

} // namespace qmpc::test
