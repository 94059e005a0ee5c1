// The whole-run time series' structure measure, and the steady-state test that waits for it.
#include "stats/time_series.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <random>
#include <vector>

namespace gpf {
namespace {

// S(k_n) straight from its definition, one complex exponential per disk and mode.
double direct_structure_max(const std::vector<double>& x, double L) {
  const int modes = std::min(TimeSeries::kPatternModes, int(std::floor(L / 5)));
  double best = 0;
  for (int n = 1; n <= modes; ++n) {
    std::complex<double> sum = 0;
    for (double xj : x) sum += std::polar(1.0, -2 * M_PI * n * xj / L);
    best = std::max(best, std::norm(sum) / double(x.size()));
  }
  return best;
}

TEST(TimeSeriesPattern, StructureMaxIsTheStructureFactorOfTheDisksAlongX) {
  std::mt19937_64 rng(11);
  const double L = 380;
  std::uniform_real_distribution<double> anywhere(0, L), slug(170, 200);
  std::vector<double> gas(3000), clustered(3000);
  for (double& x : gas) x = anywhere(rng);
  // A third of the disks in one slug 30 d long, the rest a gas.
  for (std::size_t j = 0; j < clustered.size(); ++j)
    clustered[j] = j % 3 == 0 ? slug(rng) : anywhere(rng);
  for (const auto* x : {&gas, &clustered})
    EXPECT_NEAR(TimeSeries::structure_max_of(*x, L), direct_structure_max(*x, L),
                1e-8 * direct_structure_max(*x, L));
  // Independent disks: each mode's S is exponential with mean 1; the largest of 16 exceeds 10
  // with probability 16 e^-10 = 7e-4.
  EXPECT_LT(TimeSeries::structure_max_of(gas, L), 10);
  // A slug of N/3 disks: S(k_1) ~ (N/3)^2 sinc^2 / N = 330 for the longest mode.
  EXPECT_GT(TimeSeries::structure_max_of(clustered, L), 200);
}

// Flow rate and kinetic energy flat, but the disks gather into a slug all through the window:
// steady without the pattern's series, not steady with it, and steady again once the slug has
// stopped growing.
TEST(TimeSeriesPattern, ASlugStillGrowingIsNotSteady) {
  EngineConfig c;
  c.particles = 2000;
  c.length = 380;
  c.width = 31;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(0, 1);
  std::normal_distribution<double> noise(0, 1);
  std::vector<double> u(c.particles);
  for (double& v : u) v = unit(rng);
  const auto series = [&](bool pattern, double stop_growing) {
    TimeSeries ts(c, pattern);
    Counters counters;
    for (int k = 0; k <= 600; ++k) {
      Snapshot s;
      s.time = k;
      s.length = c.length, s.width = c.width;
      // A share of the disks that grows from 0 to 0.5 by t = stop_growing sits in [170, 200).
      const double share = 0.5 * std::min(1.0, k / stop_growing);
      for (int j = 0; j < c.particles; ++j) {
        const bool in_slug = u[j] < share;
        s.x.push_back(in_slug ? 170 + 30 * unit(rng) : c.length * unit(rng));
        s.y.push_back(15);
        s.vx.push_back(50 + noise(rng));
        s.vy.push_back(noise(rng));
      }
      counters.pair_collisions =
          std::uint64_t(k) * c.particles;  // 2 collisions per particle a step
      ts.sample(s, counters);
    }
    return ts;
  };
  // Window: 300 collisions per particle = the last 150 samples.
  EXPECT_TRUE(series(false, 600).steady_since(300).has_value());
  EXPECT_FALSE(series(true, 600).steady_since(300).has_value());
  const auto settled = series(true, 200).steady_since(300);
  ASSERT_TRUE(settled.has_value());
  EXPECT_GT(*settled, 150);  // not before the slug stopped growing (t = 200), within a block
}

}  // namespace
}  // namespace gpf
