// The density-wave analysis on synthetic fields whose answers are known: pure travelling waves,
// uncorrelated disks, and an exact flux-density relation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "stats/wave_analysis.hpp"

namespace gpf {
namespace {

constexpr double kPi = 3.14159265358979323846;

bool verbose() {
  return std::getenv("GPF_TEST_VERBOSE") != nullptr;
}

struct Field {
  int rows = 0, columns = 0;
  double dt = 1, dx = 1, band_height = 1, frame_velocity = 0;
  std::vector<double> nu, j;
  Field(int r, int c) : rows(r), columns(c), nu(std::size_t(r) * c), j(std::size_t(r) * c) {}
  WaveFieldView view() const {
    return {rows, columns, dt, dx, band_height, frame_velocity, nu.data(), j.data()};
  }
};

// Fraction of a unit-diameter disk centred at 0 lying at x < s.
double below(double s) {
  const double t = std::clamp(2 * s, -1.0, 1.0);
  return 0.5 + (t * std::sqrt(1 - t * t) + std::asin(t)) / kPi;
}

// Adds a disk centred at x to one row of counts, split exactly over periodic columns.
void add_disk(double* count, int columns, double dx, double x) {
  const int first = int(std::floor((x - 0.5) / dx)), last = int(std::floor((x + 0.5) / dx));
  for (int c = first; c <= last; ++c)
    count[((c % columns) + columns) % columns] += below((c + 1) * dx - x) - below(c * dx - x);
}

// nu = 0.4 + 0.1 cos(k X - omega t) in the lab, X = x + V t for columns moving at V; k has 4
// wavelengths in L = 64, omega = 2 pi 3 / 16 (3 bins of the 16-time-unit blocks): c = 3.
Field travelling_wave(double frame_velocity) {
  Field f(512, 64);
  f.dt = 0.25;
  f.frame_velocity = frame_velocity;
  const double k = 2 * kPi * 4 / 64, omega = 2 * kPi * 3 / 16;
  for (int r = 0; r < f.rows; ++r)
    for (int m = 0; m < f.columns; ++m) {
      const double t = r * f.dt, x = (m + 0.5) * f.dx + frame_velocity * t;
      const std::size_t i = std::size_t(r) * f.columns + m;
      f.nu[i] = 0.4 + 0.1 * std::cos(k * x - omega * t);
      f.j[i] = 2.5 * f.nu[i];
    }
  return f;
}

TEST(WaveAnalysis, TravellingWaveGivesItsWavenumberAndPhaseSpeed) {
  // V = 1 keeps omega - k V = 2 pi 2 / 16 on a frequency bin, V = 0.5 puts it half-way between.
  for (const double v : {0.0, 1.0, 0.5, -2.0}) {
    SCOPED_TRACE("frame_velocity " + std::to_string(v));
    const Field f = travelling_wave(v);
    const WaveAnalysis a = analyse_waves(f.view());
    ASSERT_EQ(a.blocks, 8);
    ASSERT_EQ(a.block_rows, 64);
    ASSERT_EQ(a.mode, 3);
    EXPECT_DOUBLE_EQ(a.k[a.mode], 2 * kPi * 4 / 64);
    EXPECT_DOUBLE_EQ(a.wavelength, 16);
    EXPECT_DOUBLE_EQ(a.S_max_wavelength, 16);
    // The unwrapped phase of a pure wave is exactly linear in t: only rounding remains.
    EXPECT_NEAR(a.phase_speed, 3, 3e-9);
    EXPECT_LT(a.phase_speed_err, 3e-9);
    // j = 2.5 nu exactly: both the mean flow and the slope of j(nu) are 2.5 up to rounding.
    EXPECT_NEAR(a.mean_flow, 2.5, 1e-12);
    EXPECT_NEAR(a.kinematic_speed, 2.5, 1e-9);
    EXPECT_EQ(a.kinematic_window, 5);
    if (verbose())
      std::printf("V %g: fraction %.6f omega_peak %.6f S/noise %.3g\n", v, a.power_fraction,
                  a.omega_peak, a.S_max_over_noise);
    if (v == 0.5) {
      // Half a bin off: the periodic Hann window's 3 central bins hold 98.0 % of the power.
      EXPECT_GT(a.power_fraction, 0.975);
      EXPECT_LT(a.power_fraction, 0.985);
    } else {
      // On a bin the periodic Hann window's transform is exactly 3 bins wide.
      EXPECT_NEAR(a.power_fraction, 1, 1e-12);
      EXPECT_NEAR(a.omega_peak, 2 * kPi * 3 / 16, 1e-12);
    }
    // The spectrum peaks at k_4 and the frame frequency of the wave (sign: omega > 0 travels
    // to +x); an index error along either axis moves it.
    const auto peak = std::max_element(a.power.begin(), a.power.end()) - a.power.begin();
    const int nw = int(a.omega.size());
    EXPECT_EQ(peak / nw, 3);
    const double omega_frame = 2 * kPi * 3 / 16 - a.k[3] * v;
    EXPECT_NEAR(a.omega[peak % nw], omega_frame, 0.5 * (a.omega[1] - a.omega[0]) + 1e-12);
    // By Parseval the power summed over omega is the Hann-weighted S(k); for a pure wave
    // |a_k|^2 is constant, so the two agree to rounding.
    double total = 0;
    for (int i = 0; i < nw; ++i) total += a.power[std::size_t(3) * nw + i];
    EXPECT_NEAR(total / a.S[3], 1, 1e-12);
  }
}

// S_noise against an independent route: by Poisson summation over the column lattice,
// S_noise(k) = sum_p F(q_p)^2 B(q_p)^2, q_p = k + 2 pi p / dx, with the disk's form factor
// F = 2 J1(q / 2) / (q / 2) and the column's B = sin(q dx / 2) / (q dx / 2). Terms fall as
// p^-5, so 4000 of them each way leave < 1e-15.
double poisson_noise(double k, double dx) {
  double s = 0;
  for (int p = -4000; p <= 4000; ++p) {
    const double q = std::abs(k + 2 * kPi * p / dx);  // both factors are even in q
    const double form = q < 1e-12 ? 1 : 2 * std::cyl_bessel_j(1.0, q / 2) / (q / 2);
    const double box = q < 1e-12 ? 1 : std::sin(q * dx / 2) / (q * dx / 2);
    s += form * form * box * box;
  }
  return s;
}

TEST(WaveAnalysis, NoiseLevelMatchesPoissonSum) {
  // 0.5 and 1 make the quadrature's break points coincide, 0.4999 and 0.25001 nearly so.
  for (const double dx : {0.1, 0.25, 0.25001, 0.37, 0.4999, 0.5, 1.0, 2.3}) {
    const int columns = 2 * int(std::ceil(20 / dx));
    const double length = columns * dx;
    std::vector<double> k;
    for (const int n : {1, 3, columns / 7, columns / 4, columns / 2 - 1, columns / 2})
      k.push_back(2 * kPi * n / length);
    const std::vector<double> s0 = structure_factor_noise(k, dx);
    for (std::size_t i = 0; i < k.size(); ++i)
      EXPECT_NEAR(s0[i], poisson_noise(k[i], dx), 1e-10) << "dx " << dx << " k " << k[i];
  }
}

TEST(WaveAnalysis, UncorrelatedDisksSitAtTheNoiseLevel) {
  // 300 disks uniform in x, independent rows; dx = 0.5 makes S_noise fall to ~0.01 at the
  // largest k, so any error in it shows.
  constexpr int kDisks = 300, kRows = 400, kColumns = 200;
  Field f(kRows, kColumns);
  f.dx = 0.5;
  f.band_height = 10;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> uniform(0, kColumns * f.dx);
  std::vector<double> count(kColumns);
  for (int r = 0; r < kRows; ++r) {
    std::fill(count.begin(), count.end(), 0.0);
    for (int i = 0; i < kDisks; ++i) add_disk(count.data(), kColumns, f.dx, uniform(rng));
    for (int m = 0; m < kColumns; ++m)
      f.nu[std::size_t(r) * kColumns + m] = count[m] * (kPi / 4) / (f.dx * f.band_height);
  }
  const WaveAnalysis a = analyse_waves(f.view());
  EXPECT_NEAR(a.mean_count, kDisks, 1e-9);
  // |a_k|^2 / (N S_noise) of a sum of many independent disks is exponential (relative variance
  // 1), independently for each k < pi / dx; at k = pi / dx a_k is real up to a phase (variance
  // 2). The mean over K modes and R rows has sigma = sqrt((K + 1) / (K^2 R)): 0.0050 for all
  // 100 k, 0.0071 for the upper 50. 4 sigma each.
  const int nk = int(a.k.size());
  double all = 0, upper = 0;
  for (int n = 0; n < nk; ++n)
    all += a.S_over_noise[n], upper += n >= nk / 2 ? a.S_over_noise[n] : 0;
  all /= nk;
  upper /= nk - nk / 2;
  if (verbose())
    std::printf("S/noise mean %.4f upper half %.4f S_noise(pi/dx) %.4f max %.3f\n", all, upper,
                a.S_noise.back(), a.S_max_over_noise);
  EXPECT_NEAR(all, 1, 4 * std::sqrt(101.0 / (100.0 * 100 * kRows)));
  EXPECT_NEAR(upper, 1, 4 * std::sqrt(51.0 / (50.0 * 50 * kRows)));
  EXPECT_LT(a.S_noise.back(), 0.05);
}

TEST(WaveAnalysis, KinematicSpeedOfAQuadraticFlux) {
  // j = a + b nu + c nu^2 has dj/dnu = b + 2 c nubar at the mean.
  constexpr double ka = 0.1, kb = 1.5, kc = -2;
  const auto flux = [&](double nu) { return ka + kb * nu + kc * nu * nu; };
  Field f(160, 100);
  f.dx = 0.5;  // the automatic window is then 10 columns, 10 windows per row
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> level(0.2, 0.6);
  std::normal_distribution<double> noise(0, 0.02);
  // Constant nu across each window: the windowed j is then exactly the quadratic of the windowed
  // nu, and the fit is exact to rounding (a misplaced window mixes levels and biases it).
  std::vector<double> base(f.nu.size());
  for (int r = 0; r < f.rows; ++r)
    for (int w = 0; w < 10; ++w) {
      const double nu = level(rng);
      for (int m = 10 * w; m < 10 * w + 10; ++m) base[std::size_t(r) * f.columns + m] = nu;
    }
  for (std::size_t i = 0; i < f.nu.size(); ++i) f.nu[i] = base[i], f.j[i] = flux(base[i]);
  WaveAnalysis a = analyse_waves(f.view());
  EXPECT_EQ(a.kinematic_window, 10);
  EXPECT_NEAR(a.kinematic_speed, kb + 2 * kc * a.mean_nu, 1e-9);
  EXPECT_NEAR(a.flux_fit[2], kc, 1e-9);
  EXPECT_LT(a.kinematic_speed_err, 1e-9);

  // Gaussian noise on every column: the window mean of j gains c times the window's sample
  // variance, which for Gaussian noise is independent of the window mean, so the slope stays
  // unbiased and only scatters. The error over 8 blocks is itself a t-statistic with 7 degrees
  // of freedom: 5 error bars (p ~ 0.002).
  for (std::size_t i = 0; i < f.nu.size(); ++i) {
    f.nu[i] = base[i] + noise(rng);
    f.j[i] = flux(f.nu[i]);
  }
  a = analyse_waves(f.view());
  const double expected = kb + 2 * kc * a.mean_nu;
  if (verbose())
    std::printf("kinematic %.6f expected %.6f err %.2e\n", a.kinematic_speed, expected,
                a.kinematic_speed_err);
  EXPECT_GT(a.kinematic_speed_err, 0);
  EXPECT_NEAR(a.kinematic_speed, expected, 5 * a.kinematic_speed_err);
}

TEST(WaveAnalysis, RepeatsBitForBit) {
  Field f = travelling_wave(0.5);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0, 0.01);
  for (double& v : f.nu) v += noise(rng);
  const WaveAnalysis a = analyse_waves(f.view()), b = analyse_waves(f.view());
  EXPECT_EQ(a.power, b.power);
  EXPECT_EQ(a.S, b.S);
  EXPECT_EQ(a.phase_speed, b.phase_speed);
  EXPECT_EQ(a.kinematic_speed, b.kinematic_speed);
}

void expect_invalid(const Field& f, const WaveAnalysisOptions& o, const std::string& name) {
  try {
    analyse_waves(f.view(), o);
    ADD_FAILURE() << "no exception for " << name;
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(name), std::string::npos) << what;
    // It says what is allowed, not only what is wrong.
    EXPECT_NE(what.find("must"), std::string::npos) << what;
  }
}

TEST(WaveAnalysis, BadInputIsRefusedByName) {
  const Field good = travelling_wave(0);
  const WaveAnalysisOptions o;
  EXPECT_NO_THROW(analyse_waves(good.view(), o));
  const auto with = [&](auto change) {
    Field f = good;
    change(f);
    return f;
  };
  expect_invalid(with([](Field& f) { f.columns = 4; }), o, "columns");
  expect_invalid(with([](Field& f) { f.rows = 63; }), o, "rows");
  expect_invalid(with([](Field& f) { f.dt = std::nan(""); }), o, "dt");
  expect_invalid(with([](Field& f) { f.dx = 0; }), o, "dx");
  expect_invalid(with([](Field& f) { f.band_height = -1; }), o, "band_height");
  expect_invalid(with([](Field& f) { f.frame_velocity = INFINITY; }), o, "frame_velocity");
  expect_invalid(with([](Field& f) { f.j[70] = std::nan(""); }), o, "j[1][6]");
  Field no_nu = good;
  WaveFieldView v = no_nu.view();
  v.nu = nullptr;
  EXPECT_THROW(analyse_waves(v, o), std::invalid_argument);
  WaveAnalysisOptions bad = o;
  bad.blocks = 1;
  expect_invalid(good, bad, "blocks");
  bad = o;
  bad.kinematic_window = 65;
  expect_invalid(good, bad, "kinematic_window");
  bad = o;
  bad.lambda_min = -1;
  expect_invalid(good, bad, "lambda_min");
}

// A dense band (31 d high, like the whole channel's width) so that a pattern of a few tenths in
// nu stands far above the noise level, with Gaussian noise of sigma on every cell.
Field dense_band(int rows, int columns, double dt) {
  Field f(rows, columns);
  f.dt = dt;
  f.band_height = 31;
  return f;
}

void add_noise(Field& f, double sigma, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, sigma);
  for (double& v : f.nu) v += noise(rng);
}

// nu = 0.35 + 0.2 cos(k x - omega t) plus noise, 4 wavelengths in L = 64, c = 3 in the lab; its
// crests (0.55) stay 2.5 noise sigmas below nu_dense.
Field noisy_wave(double frame_velocity) {
  Field f = dense_band(512, 64, 0.25);
  f.frame_velocity = frame_velocity;
  const double k = 2 * kPi * 4 / 64, omega = 2 * kPi * 3 / 16;
  for (int r = 0; r < f.rows; ++r)
    for (int m = 0; m < f.columns; ++m) {
      const double t = r * f.dt, x = (m + 0.5) * f.dx + frame_velocity * t;
      f.nu[std::size_t(r) * f.columns + m] = 0.35 + 0.2 * std::cos(k * x - omega * t);
    }
  add_noise(f, 0.02, 11);
  for (std::size_t i = 0; i < f.nu.size(); ++i) f.j[i] = 2.5 * f.nu[i];
  return f;
}

TEST(WaveAnalysis, NoiseIsClassedNoneWithLowCoherence) {
  // Independent Gaussian noise on every cell: S / S_noise ~ 64 (1.97)^2 / 756 ~ 0.3 (count noise
  // 1.97 per cell against 756 disks), far below 3, and
  // the dominant mode's phase is independent from row to row. Its R(tau) is the mean of ~ 7 * 64
  // independent unit phasors, Rayleigh with sigma = 1 / sqrt(2 * 448) = 0.033 at the longest
  // lag; 0.2 is 6 sigma.
  Field f = dense_band(512, 64, 0.25);
  for (double& v : f.nu) v = 0.3;
  add_noise(f, 0.05, 3);
  const WaveAnalysis a = analyse_waves(f.view());
  EXPECT_LT(a.coherence, 0.2);
  EXPECT_EQ(a.wave_class, WaveClass::none);
  EXPECT_FALSE(a.slugs);
  EXPECT_NE(a.class_reason.find("<= 3"), std::string::npos) << a.class_reason;
}

TEST(WaveAnalysis, NoisyTravellingWaveIsCoherentAndTravelling) {
  // The noise moves a_k by ~6 against its amplitude ~250 (phase scatter ~0.03 rad): R ~ 0.999;
  // 0.95 leaves room and is far above what any incoherent pattern reaches. The frame of the
  // columns changes no R(tau) (it adds the same k V tau to every pair).
  for (const double v : {0.0, 1.0}) {
    SCOPED_TRACE("frame_velocity " + std::to_string(v));
    const WaveAnalysis a = analyse_waves(noisy_wave(v).view());
    if (verbose())
      std::printf("noisy wave V %g: S/noise %.3g coherence %.4f c %.4f +- %.2g\n", v,
                  a.S_max_over_noise, a.coherence, a.phase_speed, a.phase_speed_err);
    EXPECT_GT(a.S_max_over_noise, 20);
    EXPECT_GT(a.coherence, 0.95);
    EXPECT_EQ(a.wave_class, WaveClass::travelling) << a.class_reason;
    // Noise scatters the block speeds; 5 block errors (t with 7 degrees of freedom: p ~ 0.002).
    EXPECT_NEAR(a.phase_speed, 3, 5 * a.phase_speed_err);
    EXPECT_FALSE(a.slugs);  // < 1 % of the cells reach 0.6
  }
}

TEST(WaveAnalysis, RedrawnClustersAreStructure) {
  // Four dense clusters (Gaussian bumps, 3 d wide) at positions drawn afresh every 4 rows: strong
  // long-wave structure, but the phase of every mode is new after 4 rows. Over lags of 4 .. 64
  // rows R is the mean of ~ 448 / 4 independent phasors: sigma 0.07, and 0.3 is 4 sigma.
  Field f = dense_band(512, 64, 0.25);
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> where(0, 64);
  std::vector<double> centre(4);
  for (int r = 0; r < f.rows; ++r) {
    if (r % 4 == 0)
      for (double& c : centre) c = where(rng);
    for (int m = 0; m < f.columns; ++m) {
      double nu = 0.1;
      for (double c : centre) {
        const double d = std::remainder(m + 0.5 - c, 64.0);
        nu += 0.7 * std::exp(-d * d / (2 * 3.0 * 3.0));
      }
      f.nu[std::size_t(r) * f.columns + m] = std::min(nu, 0.85);
    }
  }
  const WaveAnalysis a = analyse_waves(f.view());
  if (verbose())
    std::printf("redrawn clusters: S/noise %.3g coherence %.4f\n", a.S_max_over_noise, a.coherence);
  EXPECT_GT(a.S_max_over_noise, 20);
  EXPECT_LT(a.coherence, 0.3);
  EXPECT_EQ(a.wave_class, WaveClass::structure);
  EXPECT_NE(a.class_reason.find("coherence"), std::string::npos) << a.class_reason;
}

TEST(WaveAnalysis, StandingWaveIsStructure) {
  // 0.4 + 0.3 cos(k x) cos(omega t): a_k is real, its phase jumps by pi at every node in time.
  // At omega tau = pi / 2 the pairs cancel: R(tau) = |<cos w t cos w (t + tau)>| / <|...|> ~ 0
  // (up to the few periods per field); 0.3 is far above that.
  Field f = dense_band(512, 64, 0.25);
  const double k = 2 * kPi * 4 / 64, omega = 2 * kPi / 10;
  for (int r = 0; r < f.rows; ++r)
    for (int m = 0; m < f.columns; ++m)
      f.nu[std::size_t(r) * f.columns + m] =
          0.4 + 0.3 * std::cos(k * (m + 0.5)) * std::cos(omega * r * f.dt);
  add_noise(f, 0.01, 5);
  const WaveAnalysis a = analyse_waves(f.view());
  if (verbose())
    std::printf("standing wave: S/noise %.3g coherence %.4f (lag %d)\n", a.S_max_over_noise,
                a.coherence, a.coherence_lag);
  EXPECT_GT(a.S_max_over_noise, 20);
  EXPECT_LT(a.coherence, 0.3);
  EXPECT_EQ(a.wave_class, WaveClass::structure);
}

TEST(WaveAnalysis, JitteringClustersFixedInTheLabAreStructure) {
  // Two clusters at fixed lab positions, each row shifted by an independent jitter of 1 d:
  // the phase of k_2 scatters by ~0.1 rad (coherent), but it does not advance. The per-block
  // speeds scatter around 0, so |c| stays within 3 block errors unless a t statistic with 7
  // degrees of freedom exceeds 3 (p ~ 0.02 for this fixed draw).
  Field f = dense_band(512, 64, 0.25);
  std::mt19937_64 rng(23);
  std::normal_distribution<double> jitter(0, 1);
  for (int r = 0; r < f.rows; ++r) {
    const double shift = jitter(rng);
    for (int m = 0; m < f.columns; ++m) {
      double nu = 0.1;
      for (const double c : {16.0, 48.0}) {
        const double d = std::remainder(m + 0.5 - c - shift, 64.0);
        nu += 0.7 * std::exp(-d * d / (2 * 4.0 * 4.0));
      }
      f.nu[std::size_t(r) * f.columns + m] = nu;
    }
  }
  const WaveAnalysis a = analyse_waves(f.view());
  if (verbose())
    std::printf("jittering clusters: S/noise %.3g coherence %.4f c %.3g +- %.2g\n",
                a.S_max_over_noise, a.coherence, a.phase_speed, a.phase_speed_err);
  EXPECT_GT(a.S_max_over_noise, 20);
  EXPECT_GT(a.coherence, 0.5);
  EXPECT_EQ(a.wave_class, WaveClass::structure);
  EXPECT_NE(a.class_reason.find("stands"), std::string::npos) << a.class_reason;
}

// Two slugs of 32 columns at nu_s = 0.8 in gas at nu_g in L = 128, shifted by one column per row
// to +x (speed dx / dt), so that every cell is exactly one of the two states; nu gets noise of
// 0.01, and j = flux(nu) cell by cell.
template <class Flux>
Field two_slugs(double dt, double nu_g, Flux flux) {
  Field f = dense_band(512, 128, dt);
  for (int r = 0; r < f.rows; ++r)
    for (int m = 0; m < f.columns; ++m)
      f.nu[std::size_t(r) * f.columns + m] = ((m - r) % 64 + 64) % 64 < 32 ? 0.8 : nu_g;
  add_noise(f, 0.01, 29);
  for (std::size_t i = 0; i < f.nu.size(); ++i) f.j[i] = flux(f.nu[i]);
  return f;
}

TEST(WaveAnalysis, RigidClusterMovesWithItsMaterial) {
  // Slugs moving at c = 2 whose disks all move at c (j = c nu), in gas moving at c / 2: the core
  // velocity is c exactly (j / nu = c in every core cell), the chord
  // (0.8 c - 0.05 c) / 0.7 = 1.07 c is not.
  const double c = 2;
  const Field f = two_slugs(0.5, 0.1, [c](double nu) { return (nu >= 0.45 ? c : c / 2) * nu; });
  const WaveAnalysis a = analyse_waves(f.view());
  if (verbose())
    std::printf("rigid: c %.6f +- %.2g core %.6f +- %.2g shock %.4f +- %.2g coherence %.4f\n",
                a.phase_speed, a.phase_speed_err, a.core_velocity.value, a.core_velocity.err,
                a.shock_speed.value, a.shock_speed.err, a.coherence);
  ASSERT_EQ(a.wave_class, WaveClass::travelling) << a.class_reason;
  EXPECT_TRUE(a.slugs) << a.slugs_reason;
  // The pattern moves one column per row exactly; the noise moves the phase of k_2 (amplitude
  // ~2000 against noise ~7) by ~3e-3 rad: the speed to within 5 block errors.
  EXPECT_NEAR(a.phase_speed, c, 5 * a.phase_speed_err);
  EXPECT_NEAR(a.core_velocity.value, c, 1e-12);            // sum c nu / sum nu, rounding only
  EXPECT_NEAR(a.shock_speed.value, 0.75 * c / 0.7, 0.01);  // noise moves the states by ~1e-3
  EXPECT_TRUE(a.core_explains);
  EXPECT_FALSE(a.shock_explains);
  EXPECT_EQ(a.slug_nature, SlugNature::moving_cluster) << a.slug_nature_reason;
  EXPECT_NEAR(a.slug_nu.value, 0.8, 0.001);  // noise 0.01 over 2^15 cells: 6e-5 per mean
  EXPECT_NEAR(a.gas_nu.value, 0.1, 0.001);
  // Two slugs of 32 d in every row and window.
  for (double s : a.slugs_per_length) EXPECT_DOUBLE_EQ(s, 2.0 / 128);
}

TEST(WaveAnalysis, KinematicWaveLetsDisksThrough) {
  // j = f(nu) = nu (10 - 5 nu): slug material moves at u(0.8) = 6, gas at u(0.2) = 9, and a front
  // between the two states at the chord (f(0.8) - f(0.2)) / 0.6 = 5 (Rankine-Hugoniot): the
  // pattern is made to move at 5 (one column per 0.2). Disks pass through: core velocity 6.
  const Field f = two_slugs(0.2, 0.2, [](double nu) { return nu * (10 - 5 * nu); });
  const WaveAnalysis a = analyse_waves(f.view());
  if (verbose())
    std::printf("kinematic: c %.6f +- %.2g core %.5f +- %.2g shock %.5f +- %.2g kin %.4f\n",
                a.phase_speed, a.phase_speed_err, a.core_velocity.value, a.core_velocity.err,
                a.shock_speed.value, a.shock_speed.err, a.kinematic_speed);
  ASSERT_EQ(a.wave_class, WaveClass::travelling) << a.class_reason;
  EXPECT_NEAR(a.phase_speed, 5, 5 * a.phase_speed_err);
  // Core velocity 10 - 5 <nu^2> / <nu> = 6 - 5 sigma^2 / 0.8 = 6 - 6e-4 for sigma = 0.01.
  EXPECT_NEAR(a.core_velocity.value, 6, 2e-3);
  // The chord of a quadratic between the two means is exact; the noise's variance cancels in
  // j_s - j_g, and the means move by ~6e-5: 1e-2 is generous.
  EXPECT_NEAR(a.shock_speed.value, 5, 1e-2);
  EXPECT_FALSE(a.core_explains);
  EXPECT_TRUE(a.shock_explains);
  EXPECT_EQ(a.slug_nature, SlugNature::kinematic_wave) << a.slug_nature_reason;
}

TEST(WaveAnalysis, SmallKinematicWaveMovesAtDjDnuWhileItsDisksMoveAtJOverNu) {
  // j = f(nu) = nu (10 - 5 nu) and nu = 0.4 + 0.05 cos(k (x - c t)) with c = f'(0.4) = 6, the
  // speed of a small kinematic wave; the disks move at j / nu = u(nu) ~ u(0.4) = 8.
  Field f = dense_band(512, 64, 0.1);
  const double k = 2 * kPi * 2 / 64, c = 6;
  for (int r = 0; r < f.rows; ++r)
    for (int m = 0; m < f.columns; ++m) {
      const double nu = 0.4 + 0.05 * std::cos(k * (m + 0.5 - c * r * f.dt));
      f.nu[std::size_t(r) * f.columns + m] = nu;
      f.j[std::size_t(r) * f.columns + m] = nu * (10 - 5 * nu);
    }
  const WaveAnalysis a = analyse_waves(f.view());
  if (verbose())
    std::printf("small kinematic: c %.6f kin %.6f U %.6f\n", a.phase_speed, a.kinematic_speed,
                a.mean_flow);
  // A sampled harmonic translates with an exactly linear phase: c to rounding.
  EXPECT_NEAR(a.phase_speed, c, 1e-9);
  // Windows of 5 columns average nu^2 over a window, not the window mean squared: the fit's
  // slope can move by up to ~ 5 var_within / amplitude ~ 1e-3 (var_within ~ (0.05 k 5)^2 / 12).
  EXPECT_NEAR(a.kinematic_speed, c, 0.01);
  // The disks: U = 10 - 5 <nu^2> / <nu> = 10 - 5 (0.16 + 0.00125) / 0.4 = 7.984.
  EXPECT_NEAR(a.mean_flow, 10 - 5 * (0.16 + 0.05 * 0.05 / 2) / 0.4, 1e-9);
}

TEST(WaveAnalysis, SlugsNeedADenseSecondMode) {
  // Uniformly random nu in [0, 0.9]: a third of the cells are dense, but nu is not bimodal.
  Field f = dense_band(512, 64, 0.25);
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> any(0, 0.9);
  for (double& v : f.nu) v = any(rng);
  const WaveAnalysis a = analyse_waves(f.view());
  EXPECT_GT(a.dense_share, 0.3);
  EXPECT_FALSE(a.slugs);
  EXPECT_NE(a.slugs_reason.find("bimodal"), std::string::npos) << a.slugs_reason;
  double total = 0;
  for (double h : a.nu_histogram) total += h;
  EXPECT_NEAR(total, 1, 1e-12);
}

TEST(WaveAnalysis, GrowingModeGivesItsGrowthRate) {
  // nu = 0.4 + 1e-4 e^{s t} cos(k x - omega t), s = 0.05, over t = 0 .. 128: S_w(k) is e^{2 s t}
  // averaged over each window, a constant factor times e^{2 s t_mid}, so ln S_w is linear in
  // t_mid with slope 2 s exactly. Noise of 1e-6 keeps every other mode finite; its share in S at
  // k_4 is ~1e-5 in the first window, which moves the rate by < 1e-5.
  constexpr double s = 0.05;
  Field f = dense_band(512, 64, 0.25);
  const double k = 2 * kPi * 4 / 64, omega = 2 * kPi * 3 / 16;
  for (int r = 0; r < f.rows; ++r)
    for (int m = 0; m < f.columns; ++m) {
      const double t = r * f.dt;
      f.nu[std::size_t(r) * f.columns + m] =
          0.4 + 1e-4 * std::exp(s * t) * std::cos(k * (m + 0.5) - omega * t);
    }
  add_noise(f, 1e-6, 37);
  const WaveAnalysis a = analyse_waves(f.view());
  ASSERT_EQ(a.growth_windows, 16);
  ASSERT_EQ(a.window_rows, 32);
  if (verbose())
    std::printf("growth: rate %.6f +- %.2g fastest %.6f at %g\n", a.growth_rate[3],
                a.growth_rate_err[3], a.fastest_growth_rate, a.fastest_growth_wavelength);
  EXPECT_EQ(a.growth_fit_windows[3], 16);  // still growing at the end: every window
  EXPECT_NEAR(a.growth_rate[3], s, 1e-4);
  EXPECT_DOUBLE_EQ(a.fastest_growth_wavelength, 16);
  EXPECT_NEAR(a.fastest_growth_rate, s, 1e-4);
  // A wave of constant amplitude grows at 0: noise moves its S_w by ~1 % from window to window
  // (8 tau apart), so a fit over >= 4 windows has |rate| ~ 1e-3; 5e-3 is 5 of those. Fewer than
  // 4 windows (the largest S_w among the first three) leave no rate.
  const WaveAnalysis steady = analyse_waves(noisy_wave(0).view());
  if (steady.growth_fit_windows[3] >= 4)
    EXPECT_NEAR(steady.growth_rate[3], 0, 5e-3);
  else
    EXPECT_TRUE(std::isnan(steady.growth_rate[3]));
}

TEST(WaveAnalysis, JsonAndObservables) {
  const Field f = travelling_wave(0);
  const WaveAnalysis a = analyse_waves(f.view());
  const nlohmann::ordered_json j = wave_json(a, 2, 5);
  std::vector<std::string> keys;
  for (const auto& [key, value] : j.items()) keys.push_back(key);
  const std::vector<std::string> expected = {"bins",
                                             "class",
                                             "slugs",
                                             "S_max_over_noise",
                                             "wavelength",
                                             "coherence",
                                             "phase_speed",
                                             "phase_speed_err",
                                             "mean_flow",
                                             "mean_flow_err",
                                             "power_fraction",
                                             "kinematic_speed",
                                             "kinematic_speed_err"};
  EXPECT_EQ(keys, expected);
  EXPECT_EQ(j["bins"], nlohmann::ordered_json({2, 5}));
  EXPECT_NEAR(j["phase_speed"].get<double>(), 3, 3e-9);
  // No wavelength reaches lambda_min: no mode, and its NaNs become null.
  WaveAnalysisOptions o;
  o.lambda_min = 1000;
  const nlohmann::ordered_json none = wave_json(analyse_waves(f.view(), o), 0, 1);
  EXPECT_TRUE(none["wavelength"].is_null());
  EXPECT_TRUE(none["phase_speed"].is_null());
  EXPECT_TRUE(none["S_max_over_noise"].is_null());
  EXPECT_FALSE(none["mean_flow"].is_null());

  const std::vector<Observable> obs = wave_observables(a, "waves/band_0");
  const auto find = [&](const std::string& path) -> const Observable& {
    for (const Observable& o : obs)
      if (o.path == path) return o;
    throw std::runtime_error("missing " + path);
  };
  const Observable& power = find("waves/band_0/power");
  EXPECT_EQ(power.shape, (std::vector<std::size_t>{32, 64}));
  EXPECT_EQ(power.values.size(), std::size_t(32 * 64));
  EXPECT_EQ(find("waves/band_0/k").unit, "d-1");
  EXPECT_EQ(find("waves/band_0/omega").unit, "tau-1");
  EXPECT_EQ(find("waves/band_0/phase_speed").unit, "d tau-1");
  EXPECT_TRUE(find("waves/band_0/phase_speed").shape.empty());
  for (const Observable& o : obs) EXPECT_FALSE(o.description.empty()) << o.path;
  EXPECT_EQ(find("waves/band_0/growth/S").shape, (std::vector<std::size_t>{16, 32}));
  EXPECT_EQ(find("waves/band_0/class").values, std::vector<double>{double(int(a.wave_class))});
}

// Every number of the report lies under an object with its unit (its counts aside), and those
// with "value" say what they were counted from.
void expect_units(const nlohmann::ordered_json& j, const std::string& path, bool unit = false) {
  if (j.is_object()) {
    if (j.contains("value")) {
      EXPECT_TRUE(j.contains("counts") && j.contains("unit")) << path;
    }
    for (const auto& [key, value] : j.items())
      if (key != "counts" && key != "bins")
        expect_units(value, path + "." + key, unit || j.contains("unit"));
  } else if (j.is_array()) {
    for (const auto& v : j) expect_units(v, path + "[]", unit);
  } else if (j.is_number()) {
    EXPECT_TRUE(unit) << path;
  }
}

TEST(WaveAnalysis, ReportCarriesUnitsCountsAndThePhaseSpeedOnlyForWaves) {
  const WaveAnalysis wave = analyse_waves(noisy_wave(0).view());
  const nlohmann::ordered_json j = wave_report_json(wave, 1, 18);
  expect_units(j, "band");
  EXPECT_EQ(j["class"], "travelling waves");
  EXPECT_NEAR(j["phase_speed"]["value"].get<double>(), 3, 0.1);
  EXPECT_EQ(j["phase_speed"]["unit"], "d tau-1");
  EXPECT_EQ(j["phase_speed"]["counts"]["blocks"], 8);
  EXPECT_TRUE(j["mean_flow"]["err"].is_number());
  EXPECT_EQ(j["counts"]["rows_used"], 512);
  // S(k, t) per window as in run.h5: [16 windows][32 k].
  ASSERT_EQ(j["growth"]["S"]["values"].size(), 16u);
  EXPECT_EQ(j["growth"]["S"]["values"][0].size(), 32u);

  Field flat = dense_band(512, 64, 0.25);
  for (double& v : flat.nu) v = 0.3;
  add_noise(flat, 0.05, 3);
  const nlohmann::ordered_json none = wave_report_json(analyse_waves(flat.view()), 1, 18);
  expect_units(none, "none");
  EXPECT_EQ(none["class"], "none");
  EXPECT_TRUE(none["phase_speed"].is_null());
  EXPECT_NE(none["phase_speed_why_not"].get<std::string>().find("none"), std::string::npos);
}

}  // namespace
}  // namespace gpf
