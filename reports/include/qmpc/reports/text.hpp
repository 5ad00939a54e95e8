#pragma once
// The forms of the engine's results that people and scripts read on a terminal: the text of a
// check, and the JSON and text of a solve.

#include <qmpc/verify/check.hpp>
#include <qmpc/verify/remedies.hpp>

#include <nlohmann/json.hpp>

#include <string>

namespace qmpc::reports {

/// A check for people: the reference, the rules, per representation its verdict and numbers.
std::string to_text(const verify::check_report& r);

/// qmpc check --remedies: one table, a row per setting and representation.
std::string to_text(const std::vector<verify::remedy_result>& r);

/// qmpc solve --json: an array with one object per representation.
nlohmann::json to_json(const verify::solve_report& r);

/// qmpc solve: a table and the warnings.
std::string to_text(const verify::solve_report& r);

} // namespace qmpc::reports
