#include <qmpc/proofs/certificate.hpp>

namespace qmpc::proofs {

posteriori evaluate(const step_data& d, const rmatrix& H, const step_point& s) {
  const int nu = d.nu, m = d.m, nx = d.n + d.q;
  std::vector<rational> F(static_cast<std::size_t>(nu)), gamma(static_cast<std::size_t>(m));
  for (int i = 0; i < nu; ++i) {
    for (int j = 0; j < nx; ++j)
      F[static_cast<std::size_t>(i)] += d.Fx(i, j) * s.x[static_cast<std::size_t>(j)];
    for (int j = 0; j < d.q; ++j)
      F[static_cast<std::size_t>(i)] += d.Fr(i, j) * s.r[static_cast<std::size_t>(j)];
  }
  for (int i = 0; i < m; ++i) {
    rational g = d.g0(i, 0);
    for (int j = 0; j < d.p; ++j) g += d.Gu(i, j) * s.u_prev[static_cast<std::size_t>(j)];
    for (int j = 0; j < nx; ++j) g += d.Gx(i, j) * s.x[static_cast<std::size_t>(j)];
    gamma[static_cast<std::size_t>(i)] = g;
  }
  // J(dU) = 1/2 dU'E dU + dU'F
  rational J = 0;
  for (int i = 0; i < nu; ++i) {
    rational row = 0;
    for (int j = 0; j < nu; ++j) row += d.E(i, j) * s.dU[static_cast<std::size_t>(j)];
    J += s.dU[static_cast<std::size_t>(i)] * (row / 2 + F[static_cast<std::size_t>(i)]);
  }
  // d(lambda) = -1/2 (M'lambda + F)' H (M'lambda + F) - lambda'gamma, the dual function
  std::vector<rational> z = F;
  for (int i = 0; i < m; ++i) {
    const rational& l = s.lambda[static_cast<std::size_t>(i)];
    if (l == 0) continue;
    for (int j = 0; j < nu; ++j) z[static_cast<std::size_t>(j)] += d.M(i, j) * l;
  }
  rational quad = 0;
  for (int i = 0; i < nu; ++i) {
    rational row = 0;
    for (int j = 0; j < nu; ++j) row += H(i, j) * z[static_cast<std::size_t>(j)];
    quad += z[static_cast<std::size_t>(i)] * row;
  }
  rational lg = 0;
  for (int i = 0; i < m; ++i)
    lg += s.lambda[static_cast<std::size_t>(i)] * gamma[static_cast<std::size_t>(i)];
  const rational dual = -quad / 2 - lg;
  posteriori out{0, J - dual};
  for (int i = 0; i < m; ++i) {
    rational mx = -gamma[static_cast<std::size_t>(i)];
    for (int j = 0; j < nu; ++j) mx += d.M(i, j) * s.dU[static_cast<std::size_t>(j)];
    if (mx > out.violation) out.violation = mx;
  }
  return out;
}

bool eigen_lower_bound(const rmatrix& E, const rational& mu) {
  rmatrix s = E;
  for (int i = 0; i < s.rows; ++i) s(i, i) -= mu;
  return positive_definite(s);
}

} // namespace qmpc::proofs
