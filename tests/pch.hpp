#pragma once
// The headers every test program parses, parsed once: the precompiled header all test targets
// share (tests/CMakeLists.txt). Nothing here may depend on a macro a test defines.

#include <qmpc/core/active_set.hpp>
#include <qmpc/core/controller.hpp>
#include <qmpc/core/scenario.hpp>
#include <qmpc/numerics/eigen.hpp>
#include <qmpc/numerics/fixed_events.hpp>
#include <qmpc/numerics/qvalue.hpp>
#include <qmpc/numerics/reference.hpp>
#include <qmpc/verify/check.hpp>

#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <rapidcheck.h>
#include <rapidcheck/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>
