#pragma once
// Sources compiled into the program (embedded.cpp).

#include <qmpc/target/export.hpp>

#include <string>

namespace qmpc::target {

/// target/measure/measure_main.cpp: the main() of the cost measurement on a target.
std::string measure_main_source();

} // namespace qmpc::target
