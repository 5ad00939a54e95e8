// The forms of a solve: JSON with every number, and a table for people.

#include <qmpc/reports/text.hpp>

#include <fmt/format.h>

namespace qmpc::reports {
namespace {

using namespace qmpc::verify;
using json = nlohmann::json;

std::vector<double> to_std(const vector<double>& v) { return {v.data(), v.data() + v.size()}; }

json rows(const matrix<double>& m) {
  json a = json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    json row = json::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
    a.push_back(row);
  }
  return a;
}

} // namespace

json to_json(const solve_report& r) {
  const json qp = {{"E", rows(r.qp.E)},
                   {"F", to_std(r.qp.F)},
                   {"M", rows(r.qp.M)},
                   {"gamma", to_std(r.qp.gamma)},
                   {"row_names", r.qp.row_names}};
  json out = json::array();
  for (const solve_result& s : r.results) {
    out.push_back({{"scenario", r.name},
                   {"file", r.file},
                   {"scalar", s.scalar},
                   {"qp", qp},
                   {"dU", s.dU},
                   {"lambda", s.lambda},
                   {"sweeps", s.sweeps},
                   {"status", s.unfit ? "data_does_not_fit" : to_string(s.status)},
                   {"converged", s.converged},
                   {"last_dlambda2", s.last_dlambda2},
                   {"tolerance_in_type", s.tolerance_in_type},
                   {"kkt",
                    {{"stationarity", s.kkt.stationarity},
                     {"primal_violation", s.kkt.primal_violation},
                     {"dual_violation", s.kkt.dual_violation},
                     {"complementarity", s.kkt.complementarity}}},
                   {"worst_row", s.worst_row},
                   {"fixed_events", verify::to_json(s.events)},
                   {"unfit", verify::to_json(s.unfit)},
                   {"options", r.options},
                   {"warnings", s.warnings}});
  }
  return out;
}

std::string to_text(const solve_report& r) {
  std::string out = fmt::format("{} ({})\nQP: {} variables, {} constraint rows; KKT residuals of "
                                "each representation's answer on the exact QP\n\n",
                                r.name, r.file, r.qp.E.rows(), r.qp.M.rows());
  if (!r.options.empty()) {
    out += "options beyond the seed in force:\n";
    for (const auto& o : r.options) out += "  " + o + "\n";
    out += "\n";
  }
  out += fmt::format("{:<14} {:<22} {:>6} {:>11} {:>11} {:>11} {:>11} {:>11}  {}\n", "scalar",
                     "status", "sweeps", "dlambda^2", "stationar.", "primal", "dual", "compl.",
                     "du(k)");
  for (const solve_result& s : r.results) {
    if (s.unfit) {
      out += fmt::format("{:<14} {:<22}\n", s.scalar, "data does not fit");
      continue;
    }
    std::string du; // the first move, the one applied
    for (std::size_t i = 0; i < static_cast<std::size_t>(r.inputs) && i < s.dU.size(); ++i)
      du += fmt::format("{}{:.4g}", i ? " " : "", s.dU[i]);
    out +=
        fmt::format("{:<14} {:<22} {:>6} {:>11.3g} {:>11.3g} {:>11.3g} {:>11.3g} {:>11.3g}  [{}]\n",
                    s.scalar, to_string(s.status), s.sweeps, s.last_dlambda2, s.kkt.stationarity,
                    s.kkt.primal_violation, s.kkt.dual_violation, s.kkt.complementarity, du);
  }
  bool any = false;
  for (const solve_result& s : r.results) {
    for (const std::string& w : s.warnings) {
      if (!any) out += "\nwarnings:\n";
      any = true;
      out += fmt::format("  {}: {}\n", s.scalar, w);
    }
  }
  return out;
}

} // namespace qmpc::reports
