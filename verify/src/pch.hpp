#pragma once
// The headers the engine's sources share, parsed once (its precompiled header).

#include <qmpc/core/active_set.hpp>
#include <qmpc/core/controller.hpp>
#include <qmpc/core/kkt.hpp>
#include <qmpc/core/scenario.hpp>
#include <qmpc/numerics/error_metrics.hpp>
#include <qmpc/numerics/qvalue.hpp>
#include <qmpc/numerics/reference.hpp>

#include <Eigen/Dense>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <string>
#include <vector>
