#include "theory/orr_sommerfeld.hpp"

#include <stdexcept>

#include "theory/chebyshev.hpp"

namespace gpf::theory {

OrrSommerfeldResult orr_sommerfeld(double re, double alpha, int n) {
  if (n < 8) throw std::invalid_argument("orr_sommerfeld: at least 8 Chebyshev intervals");
  const Eigen::VectorXd x = chebyshev_nodes(n);
  const Eigen::MatrixXd d = chebyshev_derivative(n);
  const Eigen::MatrixXd d2 = d * d, d3 = d2 * d, d4 = d2 * d2;
  // Clamped conditions v = v' = 0 built into the basis v = (1 - x^2) p(x), p = 0 at the ends
  // (Trefethen, Spectral Methods in MATLAB, program 38): the fourth derivative of v in terms of
  // the values of v at the interior points.
  const int m = n - 1;
  Eigen::MatrixXd s = Eigen::MatrixXd::Zero(n + 1, n + 1);
  for (int i = 1; i < n; ++i) s(i, i) = 1 / (1 - x[i] * x[i]);
  const Eigen::MatrixXd one_minus = (1 - x.array().square()).matrix().asDiagonal();
  const Eigen::MatrixXd full4 = (one_minus * d4 - 8 * x.asDiagonal() * d3 - 12 * d2) * s;
  const Eigen::MatrixXd D4 = full4.block(1, 1, m, m), D2 = d2.block(1, 1, m, m);
  const Eigen::MatrixXd id = Eigen::MatrixXd::Identity(m, m);
  const std::complex<double> i(0, 1);
  // s (D^2 - a^2) v = [(D^2 - a^2)^2 / Re - i a U (D^2 - a^2) + i a U''] v, U'' = -2.
  Eigen::MatrixXcd a = ((D4 - 2 * alpha * alpha * D2 + alpha * alpha * alpha * alpha * id) / re)
                           .cast<std::complex<double>>();
  Eigen::VectorXd u = (1 - x.segment(1, m).array().square()).matrix();
  a -= i * alpha * (u.asDiagonal() * (D2 - alpha * alpha * id)).cast<std::complex<double>>();
  a -= 2.0 * i * alpha * id.cast<std::complex<double>>();
  const Eigen::MatrixXd b = D2 - alpha * alpha * id;
  // B is invertible (D^2 - a^2 with Dirichlet ends is negative definite), so A x = s B x is the
  // standard problem B^-1 A x = s x, free of the infinite eigenvalues of bordered formulations.
  const Eigen::MatrixXcd ba = b.cast<std::complex<double>>().partialPivLu().solve(a);
  Eigen::ComplexEigenSolver<Eigen::MatrixXcd> es(ba, false);
  if (es.info() != Eigen::Success) throw std::runtime_error("orr_sommerfeld: QR did not converge");
  OrrSommerfeldResult r;
  r.eigenvalues = es.eigenvalues();
  int best = 0;
  for (int k = 1; k < r.eigenvalues.size(); ++k)
    if (r.eigenvalues[k].real() > r.eigenvalues[best].real()) best = k;
  r.leading = r.eigenvalues[best];
  r.growth_rate = r.leading.real();
  r.phase_speed = -r.leading.imag() / alpha;
  return r;
}

double orr_sommerfeld_neutral_re(double alpha, double re_lo, double re_hi, int n, double tol) {
  const double g_lo = orr_sommerfeld(re_lo, alpha, n).growth_rate;
  const double g_hi = orr_sommerfeld(re_hi, alpha, n).growth_rate;
  if (!(g_lo < 0 && g_hi > 0))
    throw std::invalid_argument("orr_sommerfeld_neutral_re: the range does not bracket Re_c");
  while ((re_hi - re_lo) > tol * re_lo) {
    const double mid = (re_lo + re_hi) / 2;
    (orr_sommerfeld(mid, alpha, n).growth_rate < 0 ? re_lo : re_hi) = mid;
  }
  return (re_lo + re_hi) / 2;
}

}  // namespace gpf::theory
