#pragma once
// Linear stability of plane Poiseuille flow of a Newtonian fluid (the Orr-Sommerfeld problem),
// the check of the eigenvalue machinery that the granular stability analysis builds on:
// Chebyshev collocation, a generalised eigenproblem reduced to a standard one, the leading mode.
#include <Eigen/Dense>
#include <complex>

namespace gpf::theory {

struct OrrSommerfeldResult {
  std::complex<double> leading;  // s with the largest real part; perturbations ~ exp(i a x + s t)
  double growth_rate = 0;        // Re s
  double phase_speed = 0;        // -Im s / a
  Eigen::VectorXcd eigenvalues;  // all of them, unsorted
};

// U(y) = 1 - y^2 on y in [-1, 1], no slip, Reynolds number re (centreline velocity and half
// width), streamwise wavenumber alpha, N Chebyshev intervals (N - 1 interior points).
OrrSommerfeldResult orr_sommerfeld(double re, double alpha, int n);

// The Reynolds number at which the leading growth rate at wavenumber alpha crosses zero, by
// bisection in [re_lo, re_hi] (which must bracket it) to a relative width tol.
double orr_sommerfeld_neutral_re(double alpha, double re_lo, double re_hi, int n, double tol);

}  // namespace gpf::theory
