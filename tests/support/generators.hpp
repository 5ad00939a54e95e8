#pragma once
// RapidCheck generators of MPC problems that are valid by construction (no discard loops):
//  - plants: stable companion forms with distinct poles in (-0.9, 0.9), controllable from the
//    first input, or marginally stable integrators (Am = I, the quadcopter's structure);
//  - Bm of full column rank; Cm chosen so that Cm (I - Am)^-1 Bm has full row rank (no
//    transmission zero at z = 1), so the augmented model is controllable by Wang's theorem;
//  - positive weights, rate limits that contain 0, input limits that contain u(k-1);
//  - dimensions up to 6 states, 3 inputs, N_p = 20, N_c = 5.
// Everything is drawn from integers, so counterexamples shrink to small, round numbers.
// Compiled once (generators.cpp, the test support library).

#include "support/problems.hpp"

#include <rapidcheck.h>

#include <ostream>

namespace qmpc::test {

struct problem_case {
  mpc_problem pb;
  vector<double> x;      ///< augmented state [dxm; y]
  vector<double> r;      ///< reference
  vector<double> u_prev; ///< u(k-1)
};

std::ostream& operator<<(std::ostream& os, const problem_case& c);

/// A plant: stable companion form (integrators = false) or Am = I (integrators = true, then
/// n = p = q).
plant_model gen_plant(int n, int p, int q, bool integrators);

/// A whole problem with state, reference and u(k-1).
rc::Gen<problem_case> gen_problem_case();

} // namespace qmpc::test
