#pragma once
// The headers the report's sources share, parsed once (its precompiled header).

#include <qmpc/verify/check.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <string>
#include <vector>
