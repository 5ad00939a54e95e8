#pragma once
// The shape every report part must have before `qmpc merge` combines it (part_shape.cpp).

#include "json_shape.hpp"

#include <qmpc/reports/report.hpp>

namespace qmpc::reports {

/// Throws jshape::mismatch naming the field (its path in the part) and what was expected.
void check_part_shape(const nlohmann::json& part);

} // namespace qmpc::reports
