#pragma once
// What the report's rendering files share: number formatting for people and for machines, the
// plots and the CSV files of a scenario, all read from report.json alone.

#include "document.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>

namespace qmpc::reports::detail {

using json = nlohmann::json;

/// A number for people: 3 significant digits (or `spec`); "-" when absent or not finite.
std::string num(const json& v, const char* spec = "{:.3g}");
/// An integer for people; "-" when absent.
std::string integer(const json& v);
/// A number for machines (CSV): the shortest text that reads back as the same double.
std::string exact(const json& v);
/// "[1, 2.5]" for people.
std::string vector_text(const json& v);
/// The sum of a fixed_events object's counts.
std::uint64_t events_of(const json& e);
std::string scenario_title(const json& sc);
/// "scenario-N", the prefix of a scenario's CSV files (N from 1).
std::string csv_prefix(std::size_t s);

/// The remedies side by side (verify::to_json of compare_remedies): the table that report.md,
/// index.html and qmpc check --remedies all show.
doc::table remedies_table(const json& remedies);

/// The document: everything the report says, once.
doc::document build_document(const json& report);

// the plots of a scenario (Vega-Lite)
doc::plot trajectory_plot(const json& sc, const std::string& signal);
doc::plot divergence_plot(const json& sc);
doc::plot sweeps_plot(const json& sc);
doc::plot kkt_plot(const json& sc);
doc::plot precision_plot(const json& sc);
doc::plot monte_carlo_plot(const json& sc);

// the CSV files of a scenario
std::string trajectories_csv(const json& sc);
std::string steps_csv(const json& sc);
std::string sweep_csv(const json& sweep);
std::string monte_carlo_csv(const json& mc);

} // namespace qmpc::reports::detail
