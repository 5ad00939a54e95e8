#pragma once
// Constraint rows M dU <= gamma (2.5.38-2.5.41) in the seed's order: rate rows, then input
// rows, then (an option, Wang's book) output rows; lower bound first in each pair; inside a
// block by move (or prediction step), then by input (or output).
//   gamma = g0 + Gu u(k-1) + Gx x(k)

#include <qmpc/core/prediction.hpp>
#include <qmpc/core/problem.hpp>

#include <string>
#include <vector>

namespace qmpc {

enum class bound_kind { du_min, du_max, u_min, u_max, y_min, y_max };

inline const char* to_string(bound_kind k) {
  switch (k) {
  case bound_kind::du_min: return "du_min";
  case bound_kind::du_max: return "du_max";
  case bound_kind::u_min: return "u_min";
  case bound_kind::u_max: return "u_max";
  case bound_kind::y_min: return "y_min";
  case bound_kind::y_max: return "y_max";
  }
  return "?";
}

struct row_label {
  bound_kind kind;
  int step;     ///< move (rate/input rows) or prediction step (output rows), from 1
  int channel;  ///< input (rate/input rows) or output (output rows), from 1
  double bound; ///< the physical limit this row enforces
  [[nodiscard]] std::string name() const {
    const bool out = kind == bound_kind::y_min || kind == bound_kind::y_max;
    return std::string(to_string(kind)) + (out ? "[step " : "[move ") + std::to_string(step) +
           (out ? ", output " : ", input ") + std::to_string(channel) + "]";
  }
};

template <class S>
struct constraint_rows {
  matrix<S> M;  // m x (N_c p)
  vector<S> g0; // m
  matrix<S> Gu; // m x p
  matrix<S> Gx; // m x (n+q)
  std::vector<row_label> labels;
  [[nodiscard]] Eigen::Index count() const { return M.rows(); }
  [[nodiscard]] vector<S> gamma(const vector<S>& u_prev, const vector<S>& x) const {
    return g0 + Gu * u_prev + Gx * x;
  }
};

template <class S>
constraint_rows<S> build_constraints(const constraint_limits& l, const prediction_matrices<S>& pm,
                                     Eigen::Index p, int Nc) {
  const Eigen::Index nu = Nc * p;
  const Eigen::Index q = l.y_min ? l.y_min->size() : (l.y_max ? l.y_max->size() : 0);
  const Eigen::Index Np_q = pm.H.rows();
  Eigen::Index m = 0;
  for (const auto* b : {&l.du_min, &l.du_max, &l.u_min, &l.u_max}) m += b->has_value() ? nu : 0;
  for (const auto* b : {&l.y_min, &l.y_max}) m += b->has_value() ? Np_q : 0;
  constraint_rows<S> c;
  c.M = matrix<S>::Zero(m, nu);
  c.g0 = vector<S>::Zero(m);
  c.Gu = matrix<S>::Zero(m, p);
  c.Gx = matrix<S>::Zero(m, pm.P.cols());
  Eigen::Index r = 0;
  const auto rate_block = [&](const std::optional<vector<double>>& b, bound_kind kind, int sign) {
    if (!b) return;
    for (int k = 0; k < Nc; ++k) {
      for (Eigen::Index j = 0; j < p; ++j, ++r) {
        c.M(r, k * p + j) = S(sign);
        c.g0(r) = S(sign * (*b)(j));
        c.labels.push_back({kind, k + 1, static_cast<int>(j + 1), (*b)(j)});
      }
    }
  };
  const auto input_block = [&](const std::optional<vector<double>>& b, bound_kind kind, int sign) {
    if (!b) return;
    for (int k = 0; k < Nc; ++k) {
      for (Eigen::Index j = 0; j < p; ++j, ++r) {
        for (int l2 = 0; l2 <= k; ++l2) c.M(r, l2 * p + j) = S(sign); // row of +-C2
        c.g0(r) = S(sign * (*b)(j));
        c.Gu(r, j) = S(-sign); // -+ C1 u(k-1)
        c.labels.push_back({kind, k + 1, static_cast<int>(j + 1), (*b)(j)});
      }
    }
  };
  const auto output_block = [&](const std::optional<vector<double>>& b, bound_kind kind, int sign) {
    if (!b) return;
    for (Eigen::Index i = 0; i < Np_q; ++i, ++r) {
      const Eigen::Index j = i % q;
      c.M.row(r) = S(sign) * pm.H.row(i);
      c.g0(r) = S(sign * (*b)(j));
      c.Gx.row(r) = S(-sign) * pm.P.row(i);
      c.labels.push_back({kind, static_cast<int>(i / q + 1), static_cast<int>(j + 1), (*b)(j)});
    }
  };
  rate_block(l.du_min, bound_kind::du_min, -1);
  rate_block(l.du_max, bound_kind::du_max, +1);
  input_block(l.u_min, bound_kind::u_min, -1);
  input_block(l.u_max, bound_kind::u_max, +1);
  output_block(l.y_min, bound_kind::y_min, -1);
  output_block(l.y_max, bound_kind::y_max, +1);
  return c;
}

/// The shifted warm start's map: for each row, the row of the same limit and channel one move
/// (or prediction step) later, whose lambda it starts from at the next sample; -1 where there
/// is none (the last move). Every source lies after its row.
inline std::vector<int> warm_start_shift(const std::vector<row_label>& labels) {
  std::vector<int> from(labels.size(), -1);
  for (std::size_t i = 0; i < labels.size(); ++i)
    for (std::size_t j = i + 1; j < labels.size(); ++j)
      if (labels[j].kind == labels[i].kind && labels[j].channel == labels[i].channel &&
          labels[j].step == labels[i].step + 1) {
        from[i] = static_cast<int>(j);
        break;
      }
  return from;
}

} // namespace qmpc
