#pragma once
// The headers that qmpc's libraries all parse (Eigen, Boost.Multiprecision with MPFR, the JSON
// library, the 50-digit reference type), parsed once: the precompiled header the libraries
// share (CMakeLists.txt). Only headers that no qmpc macro configures belong here.

#include <qmpc/numerics/eigen.hpp>
#include <qmpc/numerics/reference.hpp>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>
