#pragma once
// Linear stability of a steady channel flow of inelastic disks: perturbations of nu, u_x, u_y and
// T of the form phi(y) exp(i k x + s t), the Navier-Stokes-order equations linearised about the
// base state and collocated on its Chebyshev grid, the wall conditions eliminated, and the
// resulting eigenproblem s phi = A phi solved in full (docs/theory.md#linear-stability).
#include <Eigen/Dense>
#include <cmath>
#include <complex>
#include <vector>

#include "theory/channel_flow.hpp"

namespace gpf::theory {

// A base state on a grid: what the linearisation needs, so that tests can give one by hand.
struct BaseState {
  ChannelFlowParams params;  // e_n, e_w, beta_w, g, contact model
  ChannelGrid grid;
  Eigen::VectorXd nu, velocity, temperature;
};

BaseState base_of(const ChannelFlowSolution& s);

struct StabilityMode {
  std::complex<double> s;  // the eigenvalue
  // Eigenvector on the grid, normalised so that the largest |component| of all four is 1 and
  // real where it is largest.
  Eigen::VectorXcd nu, ux, uy, t;
  bool resolved = true;  // false: left out as unresolved or spurious (kSpuriousTail)
};

struct StabilityResult {
  double k = 0;
  Eigen::VectorXcd eigenvalues;  // all, unsorted
  StabilityMode leading;         // largest Re s
  double growth_rate = 0;        // Re s of the leading mode
  double phase_speed = 0;        // -Im s / k (0 at k = 0)
  int spurious = 0;              // modes left out of the leading one as unresolved
  // The largest Re s among those (-inf if none): an unresolved mode that decays more slowly than
  // the leading one is worth a look at more points.
  double unresolved_growth_rate = -INFINITY;
  std::vector<StabilityMode> modes;  // every mode, only when asked for
};

// A mode whose last two Chebyshev coefficients hold more than this share of all of them is
// not resolved by the grid (or is the grid's spurious pressure mode) and never leads.
inline constexpr double kSpuriousTail = 1e-3;

// Throws TheoryError if the eigenvalue solver fails.
StabilityResult linear_stability(const BaseState& base, double k, bool all_modes = false);

}  // namespace gpf::theory
