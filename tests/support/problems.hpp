#pragma once
// Problems for tests: the textbook examples, random problems valid by construction and QPs
// manufactured around a known solution. Compiled once (problems.cpp, the test support library).

#include <qmpc/core/hildreth.hpp>
#include <qmpc/core/problem.hpp>
#include <qmpc/core/qp.hpp>

#include <random>

namespace qmpc::test {

/// Wang (2009) Example 1.2: a = 0.8, b = 0.1, c = 1, N_p = 10, N_c = 4.
mpc_problem wang_example_1_2(double rw);

/// The companion matrix of prod (z - pole_i): controllable from e_n, eigenvalues the poles.
matrix<double> companion_matrix(const vector<double>& poles);

/// The output matrix Cm whose DC map Cm (I - Am)^-1 Bm is D (q x p, of full row rank: then the
/// plant has no transmission zero at 1), given that (I - Am)^-1 Bm has full column rank; Y
/// (q x n) chooses Cm on the part of the state space that the DC map does not reach.
matrix<double> output_with_dc_gain(const matrix<double>& Am, const matrix<double>& Bm,
                                   const matrix<double>& D, const matrix<double>& Y);

/// A stable plant in companion form (always controllable from the first input) with distinct
/// poles in (-0.9, 0.9), and an output matrix chosen so that Cm (I - Am)^-1 Bm has full row
/// rank: no transmission zero at 1. Rate and input limits contain u(k-1) = 0.
mpc_problem random_problem(std::mt19937_64& rng, int n, int p, int q, int Np, int Nc);

struct manufactured_qp {
  qp_instance<double> qp;
  vector<double> x;      ///< the optimum
  vector<double> lambda; ///< its unique multipliers
};

/// min 1/2 x'Ex + x'F s.t. Mx <= gamma with a chosen optimum: the first `active` rows hold
/// with equality and multipliers in [0.5, 2]; the others have slack in [0.1, 1].
manufactured_qp manufacture_qp(std::mt19937_64& rng, int nv, int m, int active);

} // namespace qmpc::test

namespace qmpc {
// The QP and the literal procedure in double, which only tests use (the library has them in 50
// digits), compiled once in problems.cpp instead of in each test that calls them.
extern template qp_structure<double> build_qp<double>(const mpc_problem&);
extern template qp_instance<double> instantiate<double>(const qp_structure<double>&,
                                                        const vector<double>&,
                                                        const vector<double>&,
                                                        const vector<double>&);
extern template hildreth_result<double> hildreth_literal<double>(const qp_instance<double>&,
                                                                 const solver_settings&);
} // namespace qmpc
