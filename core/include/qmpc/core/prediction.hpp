#pragma once
// Prediction matrices (2.5.33): Y = P x(k) + H dU, built by recursion on C A^k and A^k B.

#include <qmpc/core/model.hpp>

namespace qmpc {

template <class S>
struct prediction_matrices {
  matrix<S> P; // (N_p q) x (n+q): [CA; CA^2; ...; CA^{N_p}]
  matrix<S> H; // (N_p q) x (N_c p): block (i, j) = C A^{i-j} B for i >= j
};

template <class S>
prediction_matrices<S> predict(const augmented_model<S>& a, int Np, int Nc) {
  const Eigen::Index q = a.C.rows();
  const Eigen::Index p = a.B.cols();
  const Eigen::Index N = a.A.rows();
  prediction_matrices<S> pm;
  pm.P = matrix<S>(Np * q, N);
  pm.H = matrix<S>::Zero(Np * q, Nc * p);
  matrix<S> CAk = a.C * a.A; // C A^k, k = 1..N_p
  matrix<S> AkB = a.B;       // A^k B, k = 0..N_p-1
  for (int i = 0; i < Np; ++i) {
    pm.P.middleRows(i * q, q) = CAk;
    const matrix<S> markov = a.C * AkB; // C A^i B
    for (int j = 0; j + i < Np && j < Nc; ++j) pm.H.block((i + j) * q, j * p, q, p) = markov;
    if (i + 1 < Np) {
      CAk = (CAk * a.A).eval();
      AkB = (a.A * AkB).eval();
    }
  }
  return pm;
}

} // namespace qmpc
