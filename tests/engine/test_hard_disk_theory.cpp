// Elastic and inelastic hard disks in a periodic box without gravity, against kinetic theory:
// equation of state from the collision virial, Enskog collision rate, Maxwellian velocities,
// and Haff's law of homogeneous cooling.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <ostream>
#include <random>
#include <vector>

#include "engine/initial_state.hpp"
#include "engine/simulation.hpp"
#include "physics_support.hpp"

namespace gpf {
namespace {

using namespace physics_test;

// ---------------------------------------------------------------------------------------------
// Equilibrium fluid: pressure and collision rate.

// Sums the collision virial r_ij . dp_i and counts pair collisions.
class VirialObserver : public CollisionObserver {
 public:
  void on_collision(const CollisionRecord& c) override {
    if (c.kind != CollisionKind::pair) return;
    virial += c.dx * c.dpx + c.dy * c.dpy;
    ++pairs;
  }
  double virial = 0;
  std::uint64_t pairs = 0;
};

struct EquilibriumMeasurement {
  MeanAndError z;        // compressibility factor PA / (N T)
  MeanAndError omega;    // collisions per particle per unit time
  MeanAndError mean_gn;  // <|g_n|> over collisions, in units of sqrt(pi T)
  double temperature = 0;
  double number_density = 0;
};

// Equilibrates an elastic fluid, then measures in `blocks` time blocks of equal length. Each block
// spans ~50 collisions per particle, far longer than the decay time of the virial's fluctuations
// (a few collision times), so the block values are independent samples.
EquilibriumMeasurement measure_equilibrium(double nu, std::uint64_t seed) {
  constexpr int kParticles = 1000;
  constexpr double kEquilibration = 100;  // collisions per particle: melts the lattice start
  constexpr double kMeasurement = 1000;   // collisions per particle
  constexpr int kBlocks = 20;
  const EngineConfig c = periodic_box(kParticles, nu, 1.0, seed);
  Simulation sim(c);
  VirialObserver all;
  sim.set_observer(&all);
  sim.advance_collisions(static_cast<std::uint64_t>(kEquilibration * kParticles / 2));
  const double omega_estimate = 2.0 * all.pairs / (kParticles * sim.time());
  const double block_time = kMeasurement / kBlocks / omega_estimate;

  EquilibriumMeasurement m;
  m.temperature = sim.kinetic_energy() / kParticles;  // constant: elastic collisions
  m.number_density = kParticles / (c.length * c.width);
  const double t = m.temperature;
  std::vector<double> z, omega, gn;
  for (int b = 0; b < kBlocks; ++b) {
    VirialObserver block;
    sim.set_observer(&block);
    sim.advance_to(sim.time() + block_time);
    // P A = N T + (1 / (2 dt)) sum r_ij . dp_i  (2D virial theorem for impulsive forces).
    z.push_back(1 + block.virial / (2 * block_time * kParticles * t));
    omega.push_back(2.0 * block.pairs / (kParticles * block_time));
    // Elastic, d = 1: r_ij . dp_i = |g_n| at each collision.
    gn.push_back(block.virial / block.pairs / std::sqrt(kPi * t));
  }
  m.z = mean_and_error(z);
  m.omega = mean_and_error(omega);
  m.mean_gn = mean_and_error(gn);
  return m;
}

// Accuracy of the reference formulas for the true hard-disk fluid, from their deviation from the
// accurate molecular-dynamics fits (Kolafa & Rottner 2006; Liu 2020, whose fluid EOS
// (1 + nu^2/8 + nu^3/18 - 4 nu^4/21) / (1 - nu)^2 agrees with Luding's to 0.02 % at 0.2, 0.1 % at
// 0.5 and 0.4 % at 0.65), plus 0.1-0.2 % for the O(1/N) finite-size and microcanonical
// corrections at N = 1000. Henderson's g0 is 0.04 % high at 0.2, 0.6 % at 0.5 and 2-2.5 % at
// 0.65.
struct FluidCase {
  double nu;
  double luding_accuracy;     // relative, for Z and for the contact value
  double henderson_accuracy;  // relative, for the contact value g0
};

// Readable test names in ctest (instead of the parameter's bytes).
void PrintTo(const FluidCase& c, std::ostream* os) {
  *os << "nu = " << c.nu;
}

class EquilibriumFluid : public ::testing::TestWithParam<FluidCase> {};

TEST_P(EquilibriumFluid, VirialPressureMatchesEquationOfState) {
  const FluidCase p = GetParam();
  const EquilibriumMeasurement m = measure_equilibrium(p.nu, 21);
  const double z_ref = z_luding_fluid(p.nu);
  if (verbose())
    std::printf("nu %.2f: Z = %.5f +- %.5f, Luding %.5f, Henderson %.5f\n", p.nu, m.z.mean,
                m.z.error, z_ref, z_henderson(p.nu));
  // 4 standard errors (block averaging, 19 degrees of freedom: p ~ 1e-3) plus the accuracy of
  // the reference. A 1 % error in the collision impulses would move Z - 1 by 1 %, e.g. by 0.03
  // at nu = 0.5 against a tolerance of 0.03.
  EXPECT_NEAR(m.z.mean, z_ref, 4 * m.z.error + p.luding_accuracy * z_ref)
      << "nu = " << p.nu << ", Henderson " << z_henderson(p.nu);
  EXPECT_LT(m.z.error, 0.002 * m.z.mean) << "statistics too poor for the test to mean much";
}

TEST_P(EquilibriumFluid, CollisionRateMatchesEnskog) {
  const FluidCase p = GetParam();
  const EquilibriumMeasurement m = measure_equilibrium(p.nu, 22);
  const double n = m.number_density, t = m.temperature;
  // With Henderson's g0 (docs/model.md#knudsen-number); the tolerance includes Henderson's own
  // error.
  const double henderson = enskog_collision_rate(n, g0_henderson(p.nu), t);
  EXPECT_NEAR(m.omega.mean / henderson, 1.0, 4 * m.omega.error / henderson + p.henderson_accuracy)
      << "nu = " << p.nu;
  // With the more accurate contact value of Luding's EOS, g = (Z - 1) / (2 nu).
  const double luding = enskog_collision_rate(n, (z_luding_fluid(p.nu) - 1) / (2 * p.nu), t);
  if (verbose())
    std::printf("nu %.2f: omega / Enskog = %.5f (Henderson g0), %.5f (Luding), error %.5f\n", p.nu,
                m.omega.mean / henderson, m.omega.mean / luding, m.omega.error / luding);
  EXPECT_NEAR(m.omega.mean / luding, 1.0, 4 * m.omega.error / luding + p.luding_accuracy)
      << "nu = " << p.nu;
}

// In equilibrium both omega = 2 sqrt(pi) n g(d+) sqrt(T) and Z = 1 + 2 nu g(d+) hold exactly
// with the true contact value, so the measured rate must agree with the measured pressure with
// no model error at all. Equivalently, the mean normal speed of colliding pairs is sqrt(pi T)
// (relative velocity Maxwellian with variance 2T, weighted by the flux g_n). Tolerance: 4
// standard errors plus 2/N for the microcanonical ensemble (T = K/N against K/(N - 1), etc.).
TEST_P(EquilibriumFluid, CollisionRateMatchesVirialContactValue) {
  const FluidCase p = GetParam();
  const EquilibriumMeasurement m = measure_equilibrium(p.nu, 23);
  const double contact = (m.z.mean - 1) / (2 * p.nu);
  const double predicted = enskog_collision_rate(m.number_density, contact, m.temperature);
  if (verbose())
    std::printf("nu %.2f: omega / (virial contact) = %.5f, <|g_n|> / sqrt(pi T) = %.5f +- %.5f\n",
                p.nu, m.omega.mean / predicted, m.mean_gn.mean, m.mean_gn.error);
  // omega / predicted = sqrt(pi T) / <|g_n|> identically, so both share the block error of g_n.
  EXPECT_NEAR(m.omega.mean / predicted, 1.0, 4 * m.mean_gn.error + 2e-3);
  EXPECT_NEAR(m.mean_gn.mean, 1.0, 4 * m.mean_gn.error + 2e-3);
}

INSTANTIATE_TEST_SUITE_P(AreaFractions, EquilibriumFluid,
                         ::testing::Values(FluidCase{0.2, 0.003, 0.003},
                                           FluidCase{0.5, 0.003, 0.01},
                                           FluidCase{0.65, 0.01, 0.035}),
                         [](const auto& info) {
                           return "nu" + std::to_string(static_cast<int>(info.param.nu * 100));
                         });

// ---------------------------------------------------------------------------------------------
// Relaxation to the Maxwellian.

// Uniform in [0, 1) from 53 random bits (portable, unlike std::uniform_real_distribution).
double uniform01(std::mt19937_64& rng) {
  return (rng() >> 11) * 0x1.0p-53;
}

// All speeds equal (sqrt(2 T0), so T = T0) in random directions, in opposite pairs so that the
// total momentum is zero; positions from the engine's lattice placement. The x component of such
// velocities has the arcsine distribution: kurtosis 1.5, far from the Gaussian's 3.
std::vector<DiskState> equal_speed_start(const EngineConfig& c, std::uint64_t seed) {
  std::vector<DiskState> disks = lattice_placement(c);
  std::mt19937_64 rng(seed);
  const double speed = std::sqrt(2 * c.temperature);
  for (size_t k = 0; k + 1 < disks.size(); k += 2) {
    const double phi = 2 * kPi * uniform01(rng);
    disks[k].vx = speed * std::cos(phi);
    disks[k].vy = speed * std::sin(phi);
    disks[k + 1].vx = -disks[k].vx;
    disks[k + 1].vy = -disks[k].vy;
  }
  return disks;
}

struct Moments {
  double skewness = 0, kurtosis = 0;
};

Moments moments(const std::vector<double>& u) {
  const double n = static_cast<double>(u.size());
  double m1 = 0;
  for (double x : u) m1 += x;
  m1 /= n;
  double m2 = 0, m3 = 0, m4 = 0;
  for (double x : u) {
    const double d = x - m1, d2 = d * d;
    m2 += d2;
    m3 += d2 * d;
    m4 += d2 * d2;
  }
  m2 /= n, m3 /= n, m4 /= n;
  return {m3 / std::pow(m2, 1.5), m4 / (m2 * m2)};
}

// Kolmogorov-Smirnov distance between the sample and the Gaussian N(0, sigma^2).
double ks_distance_to_gaussian(std::vector<double> u, double sigma) {
  std::sort(u.begin(), u.end());
  const double n = static_cast<double>(u.size());
  double d = 0;
  for (size_t k = 0; k < u.size(); ++k) {
    const double f = 0.5 * std::erfc(-u[k] / (sigma * std::sqrt(2.0)));
    d = std::max({d, std::abs(f - k / n), std::abs((k + 1) / n - f)});
  }
  return d;
}

TEST(HardDiskTheory, VelocitiesRelaxToMaxwellian) {
  constexpr int kParticles = 1000;
  constexpr int kSnapshots = 50;
  constexpr int kBlocks = 10;  // of kSnapshots / kBlocks snapshots each, for the error bars
  EngineConfig c = periodic_box(kParticles, 0.3, 1.0, 31);
  Simulation sim(c, equal_speed_start(c, 32));
  // ~20 collisions per particle: the velocity distribution relaxes within a few.
  sim.advance_collisions(20 * kParticles / 2);
  const double omega = 2.0 * sim.counters().pair_collisions / (kParticles * sim.time());
  // Snapshots 4 collision times apart: a velocity keeps ~e^-4 of its memory, so consecutive
  // snapshots are nearly independent samples.
  const double spacing = 4 / omega;
  const double t = sim.kinetic_energy() / kParticles;  // sigma^2 = T, exact (energy conserved)

  std::vector<double> pooled;
  std::vector<double> block_skew, block_kurt;
  std::vector<double> block;
  Snapshot s;
  for (int k = 1; k <= kSnapshots; ++k) {
    sim.advance_to(sim.time() + spacing);
    sim.snapshot(s);
    for (int i = 0; i < kParticles; ++i) {
      // u_x = c_x: the mean velocity is zero (total momentum zero, conserved).
      block.push_back(s.vx[i]);
      block.push_back(s.vy[i]);
    }
    if (k % (kSnapshots / kBlocks) == 0) {
      const Moments bm = moments(block);
      block_skew.push_back(bm.skewness);
      block_kurt.push_back(bm.kurtosis);
      pooled.insert(pooled.end(), block.begin(), block.end());
      block.clear();
    }
  }
  const double samples = static_cast<double>(pooled.size());
  const Moments all = moments(pooled);
  const MeanAndError skew = mean_and_error(block_skew);
  const MeanAndError kurt = mean_and_error(block_kurt);
  // The exact microcanonical reference: velocities uniform on the energy sphere in n = 2N - 2
  // dimensions (momentum fixed), whose one-component kurtosis is 3n / (n + 2) = 2.994 for N =
  // 1000; skewness 0. Tolerance: 5 standard errors, the larger of the block estimate and the
  // independent-sample value (sqrt(6/M), sqrt(24/M)); about 0.04 in kurtosis, against 1.5 at the
  // start.
  const double n_dof = 2.0 * kParticles - 2;
  const double kurt_ref = 3 * n_dof / (n_dof + 2);
  const double ks = ks_distance_to_gaussian(pooled, std::sqrt(t));
  if (verbose())
    std::printf("skewness %.4f (+- %.4f), kurtosis %.4f (+- %.4f, ref %.4f), KS %.5f (crit %.5f)\n",
                all.skewness, skew.error, all.kurtosis, kurt.error, kurt_ref, ks,
                1.95 / std::sqrt(samples / 2));
  EXPECT_NEAR(all.skewness, 0.0, 5 * std::max(skew.error, std::sqrt(6 / samples)));
  EXPECT_NEAR(all.kurtosis, kurt_ref, 5 * std::max(kurt.error, std::sqrt(24 / samples)));
  // Kolmogorov-Smirnov against N(0, T). The critical distance at p = 1e-3 is 1.95 / sqrt(M);
  // we take M as half the samples, for the residual correlation between snapshots and between
  // the disks of one snapshot (total momentum and energy are fixed). The equal-speed start is
  // ~0.1 away.
  EXPECT_LT(ks, 1.95 / std::sqrt(samples / 2));
}

// ---------------------------------------------------------------------------------------------
// Homogeneous cooling: Haff's law.
//
// Constant e_n = 0.95, TC off (tc = 0). Each collision dissipates (1 - e^2) g_n^2 / 4 and
// <g_n^2> = 4T over collisions, so T(tau) = T0 exp(-(1 - e^2) tau / 2) with tau = collisions
// per particle; with omega = omega0 sqrt(T / T0) this gives T(t) = T0 / (1 + t / t0)^2,
// t0 = 4 / ((1 - e^2) omega0).
//
// Box size: the homogeneous cooling state is unstable to shear (vortex) modes of wavenumber
// k < k_c with nu_s k_c^2 = zeta / 2 (shear decays as nu_s k^2, thermal speed as zeta / 2). With
// the dilute 2D values nu_s = sqrt(2T/pi) l and zeta = (1 - e^2) sqrt(pi T / 2) / (2 l), the
// critical box is L_c = 2 pi / k_c = 2 sqrt(8 pi) l / sqrt(1 - e^2) ~ 10 l / sqrt(1 - e^2), with
// l = 1 / (2 sqrt(2) n d g0) the mean free path (cf. Brey, Ruiz-Montero & Moreno, PRE 55, 2846,
// 1997; the clustering mode goes unstable only at larger L). For nu = 0.05 (l = 5.1 d), e = 0.95:
// L_c ~ 165 d, and N = 500 gives L = 89 d, about half of it.
//
// Accuracy of the law: the cooling state is not exactly Maxwellian. Its Sonine coefficient in 2D
// is a2 = 16 (1-e)(1-2e^2) / (57 - 25 e + 30 e^2 (1-e)) = -0.019 at e = 0.95 (van Noije & Ernst,
// Granular Matter 1, 57, 1998), which multiplies the cooling rate in time by (1 + 3 a2 / 16) and
// the collision rate by (1 - a2 / 16); we compare against these corrected rates (-0.35 % in t,
// -0.47 % in tau). What is left: precollision velocity correlations at nu = 0.05, the growth of
// a2 from 0 during the first few collisions, O(1/N) effects: well under 1 %. Tolerance 1 % on
// top of 4 standard errors over 32 seeds (~0.7 %).
constexpr double kRestitution = 0.95;
constexpr int kCoolingParticles = 500;
constexpr double kCoolingNu = 0.05;
constexpr int kCoolingSeeds = 32;
constexpr int kCoolingSamples = 60;  // one per collision per particle: tau = 1..60, T/T0 ~ 0.05

double sonine_a2(double e) {
  return 16 * (1 - e) * (1 - 2 * e * e) / (57 - 25 * e + 30 * e * e * (1 - e));
}

struct CoolingCurve {
  std::vector<double> tau, t, temperature;
};

CoolingCurve cooling_run(std::uint64_t seed) {
  EngineConfig c = periodic_box(kCoolingParticles, kCoolingNu, kRestitution, seed);
  c.tc = 0;
  Simulation sim(c);
  CoolingCurve curve;
  for (int k = 1; k <= kCoolingSamples; ++k) {
    sim.advance_collisions(kCoolingParticles / 2);
    curve.tau.push_back(sim.collisions_per_particle());
    curve.t.push_back(sim.time());
    curve.temperature.push_back(sim.kinetic_energy() / kCoolingParticles);
  }
  EXPECT_EQ(sim.counters().tc_elastic, 0u) << "tc = 0: the TC rule must never act";
  return curve;
}

std::vector<CoolingCurve> cooling_runs() {
  std::vector<CoolingCurve> runs;
  for (int s = 0; s < kCoolingSeeds; ++s) runs.push_back(cooling_run(100 + s));
  return runs;
}

// Largest deviation of y from its fitted line.
double worst_residual(const std::vector<double>& x, const std::vector<double>& y, Line l) {
  double worst = 0;
  for (size_t k = 0; k < x.size(); ++k) worst = std::max(worst, std::abs(y[k] - l.at(x[k])));
  return worst;
}

TEST(HardDiskTheory, HaffLawInCollisionsPerParticle) {
  std::vector<double> slopes, worst;
  for (const CoolingCurve& r : cooling_runs()) {
    std::vector<double> log_t;
    for (double t : r.temperature) log_t.push_back(std::log(t));  // T0 = 1
    const Line l = fit_line(r.tau, log_t);
    slopes.push_back(l.slope);
    worst.push_back(worst_residual(r.tau, log_t, l));
  }
  const double a2 = sonine_a2(kRestitution);
  const double expected =
      -(1 - kRestitution * kRestitution) / 2 * (1 + 3 * a2 / 16) / (1 - a2 / 16);
  const MeanAndError slope = mean_and_error(slopes);
  if (verbose())
    std::printf("d ln T / d tau = %.5f +- %.5f, expected %.5f (ratio %.4f), worst residual %.4f\n",
                slope.mean, slope.error, expected, slope.mean / expected,
                *std::max_element(worst.begin(), worst.end()));
  EXPECT_NEAR(slope.mean / expected, 1.0, 4 * slope.error / -expected + 0.01);
  // Straight in tau: one run's ln T scatters by (1 - e^2) sqrt(M) / N ~ 0.025 at M = 15000
  // collisions (each collision removes an exponentially distributed fraction of energy); a
  // residual of 0.1 is 4 such standard deviations, while ln T falls by 2.9.
  for (double w : worst) EXPECT_LT(w, 0.1);
}

TEST(HardDiskTheory, HaffLawInTime) {
  std::vector<double> inverse_t0, worst;
  for (const CoolingCurve& r : cooling_runs()) {
    std::vector<double> x{0}, y{1};  // 1 / sqrt(T / T0) at t = 0
    for (size_t k = 0; k < r.t.size(); ++k) {
      x.push_back(r.t[k]);
      y.push_back(1 / std::sqrt(r.temperature[k]));
    }
    const Line l = fit_line(x, y);
    inverse_t0.push_back(l.slope);
    // Relative to the value: 1 / sqrt(T) scatters by half the scatter of ln T, ~1.3 %.
    double w = 0;
    for (size_t k = 0; k < x.size(); ++k) w = std::max(w, std::abs(y[k] / l.at(x[k]) - 1));
    worst.push_back(w);
  }
  const double n = 4 * kCoolingNu / kPi;  // number density N / A
  const double omega0 = enskog_collision_rate(n, g0_henderson(kCoolingNu), 1.0);
  const double a2 = sonine_a2(kRestitution);
  const double expected = (1 - kRestitution * kRestitution) * omega0 / 4 * (1 + 3 * a2 / 16);
  const MeanAndError slope = mean_and_error(inverse_t0);
  if (verbose())
    std::printf("1/t0 = %.6f +- %.6f, Enskog %.6f (ratio %.4f), worst relative residual %.4f\n",
                slope.mean, slope.error, expected, slope.mean / expected,
                *std::max_element(worst.begin(), worst.end()));
  EXPECT_NEAR(slope.mean / expected, 1.0, 4 * slope.error / expected + 0.01);
  // An exponential decay in t (T^-1/2 growing by e^1.45 ~ 4.3x over the run) would miss a
  // straight line by tens of percent; 5 % is ~4 standard deviations of the scatter.
  for (double w : worst) EXPECT_LT(w, 0.05);
}

}  // namespace
}  // namespace gpf
