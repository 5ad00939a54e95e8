#pragma once
// The built-in scenarios that many tests run, by path.

#include "qmpc_test_paths.hpp"

#include <string>

namespace qmpc::test {

inline const std::string quad = std::string(QMPC_SCENARIO_DIR) + "/quadcopter_rate.json";
inline const std::string narrow =
    std::string(QMPC_SCENARIO_DIR) + "/double_integrator_constrained.json";

} // namespace qmpc::test
