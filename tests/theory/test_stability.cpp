// The granular stability operator on a state whose modes are known by hand: elastic disks at rest
// and uniform, no gravity, frictionless (beta_w = 1) elastic walls. Then perturbations uniform
// across the channel obey the one-dimensional linearised equations, and at k = 0 the velocity
// along the walls diffuses with free-slip walls.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>

#include "theory/stability.hpp"

using namespace gpf::theory;
using Complex = std::complex<double>;

namespace {

constexpr double kNu = 0.3, kT = 1.5, kW = 10;

BaseState uniform_state(int n) {
  BaseState b;
  b.params.width = kW, b.params.area_fraction = kNu, b.params.e_n = 1, b.params.e_w = 1;
  b.params.beta_w = 1, b.params.gravity = 0;
  b.grid = channel_grid(n, kW);
  b.nu = Eigen::VectorXd::Constant(n + 1, kNu);
  b.velocity = Eigen::VectorXd::Zero(n + 1);
  b.temperature = Eigen::VectorXd::Constant(n + 1, kT);
  return b;
}

double distance_to_spectrum(const Eigen::VectorXcd& spectrum, Complex s) {
  double best = INFINITY;
  for (const Complex& z : spectrum) best = std::min(best, std::abs(z - s));
  return best;
}

Transport<double> uniform_transport() {
  return transport(kNu, kT, 1.0, ContactModel::torquato);
}

}  // namespace

TEST(Stability, ShearDiffusionModesAtZeroWavenumber) {
  const StabilityResult r = linear_stability(uniform_state(32), 0);
  const Transport<double> k = uniform_transport();
  // rho s u = mu u'' with u' = 0 at the walls: s = -(mu / rho) (j pi / W)^2, u = cos(j pi y / W).
  for (int j = 1; j <= 3; ++j) {
    const double s = -(k.viscosity / k.rho) * std::pow(j * std::numbers::pi / kW, 2);
    // Spectral accuracy for cos(3 pi y / W) on 33 points: far below 1e-8 relative.
    EXPECT_LT(distance_to_spectrum(r.eigenvalues, s), 1e-8 * std::abs(s)) << j;
  }
  // Nothing grows in an elastic gas at rest.
  EXPECT_LT(r.growth_rate, 1e-8);
}

TEST(Stability, LongitudinalModesUniformAcrossTheChannel) {
  // nu, u_x, T uniform in y (u_y = 0) satisfy the wall conditions, and obey
  //   s nu = -i k nu0 u,  rho s u = -i k (p_nu nu + p_T T) - k^2 (zeta + mu) u,
  //   rho s T = -i k p u - k^2 lambda T:
  // a sound pair and a heat mode, all three of which must be eigenvalues of the operator.
  const double kx = 0.7;
  const StabilityResult r = linear_stability(uniform_state(24), kx);
  const Transport<double> t = uniform_transport();
  const double h = 1e-30;
  const double p_nu =
      transport(Complex(kNu, h), Complex(kT), 1.0, ContactModel::torquato).pressure.imag() / h;
  const double p_t =
      transport(Complex(kNu), Complex(kT, h), 1.0, ContactModel::torquato).pressure.imag() / h;
  const Complex i(0, 1);
  Eigen::Matrix3cd m;
  m << 0, -i * kx * kNu, 0,                                                                      //
      -i * kx * p_nu / t.rho, -kx * kx * (t.bulk + t.viscosity) / t.rho, -i * kx * p_t / t.rho,  //
      0, -i * kx * t.pressure / t.rho, -kx * kx * t.conductivity / t.rho;
  const Eigen::Vector3cd s = m.eigenvalues();
  for (int j = 0; j < 3; ++j)
    EXPECT_LT(distance_to_spectrum(r.eigenvalues, s[j]), 1e-8 * std::abs(s[j])) << s[j];
  // The sound pair propagates: a non-zero imaginary part.
  EXPECT_GT(std::abs(s[0].imag()) + std::abs(s[1].imag()) + std::abs(s[2].imag()), 0.1);
  EXPECT_LT(r.growth_rate, 1e-8);
}

TEST(Stability, NeighbouringSteadyStateIsANeutralModeAtZeroWavenumber) {
  // At k = 0 the steady flows of slightly different mean area fraction are steady solutions of
  // the same equations, so their difference is a mode with s = 0, and its shape is the derivative
  // of the steady profiles with respect to the mean area fraction.
  ChannelFlowParams p;
  p.width = 20, p.area_fraction = 0.3, p.e_n = 0.95, p.e_w = 0.95, p.beta_w = 0.8, p.points = 32;
  const ChannelFlowSolution s = solve_channel_flow(p);
  const StabilityResult r = linear_stability(base_of(s), 0);
  const Transport<double> t = transport(0.3, s.temperature.mean(), p.e_n, p.contact);
  // The decay rate of the slowest viscous mode sets the scale; the neutral mode is zero to the
  // base state's residual (1e-9 relative), far below 1e-5 of that scale.
  const double scale = t.viscosity / t.rho * std::pow(std::numbers::pi / p.width, 2);
  Eigen::Index at = 0;
  r.eigenvalues.cwiseAbs().minCoeff(&at);
  EXPECT_LT(std::abs(r.eigenvalues[at]), 1e-5 * scale);
  // It is the leading mode too: nothing in this base state grows.
  EXPECT_LT(r.growth_rate, 1e-5 * scale);
  // Shape: d nu / d nu_mean by central differences (error ~ 1e-6 from the step), against the
  // leading mode's nu (the neutral one), both scaled to their largest value.
  ChannelFlowParams lo = p, hi = p;
  lo.area_fraction -= 1e-3, hi.area_fraction += 1e-3;
  const Eigen::VectorXd dnu = solve_channel_flow(hi).nu - solve_channel_flow(lo).nu;
  const Eigen::VectorXd shape = dnu / dnu.cwiseAbs().maxCoeff();
  // The collocation also has a spurious pressure mode p' ~ T_N with s = 0 at k = 0
  // (docs/theory.md#linear-stability), which the eigensolver may mix with the physical one: the
  // shape must lie in the span of the nu parts of the modes with s = 0.
  const StabilityResult all = linear_stability(base_of(s), 0, true);
  std::vector<Eigen::VectorXcd> null;
  for (const StabilityMode& mode : all.modes)
    if (std::abs(mode.s) < 1e-5 * scale) null.push_back(mode.nu);
  ASSERT_GE(null.size(), 1u);
  ASSERT_LE(null.size(), 2u);
  Eigen::MatrixXcd basis(shape.size(), Eigen::Index(null.size()));
  for (std::size_t j = 0; j < null.size(); ++j) basis.col(Eigen::Index(j)) = null[j];
  const Eigen::VectorXcd target = shape.cast<Complex>();
  const Eigen::VectorXcd fit = basis * basis.colPivHouseholderQr().solve(target);
  EXPECT_LT((fit - target).cwiseAbs().maxCoeff(), 1e-4);
}
