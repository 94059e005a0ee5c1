// Initial placement and velocities: non-overlapping up to high density, Maxwellian moments
// exact by construction, and a pure function of the seed.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "engine/initial_state.hpp"
#include "engine/simulation.hpp"

using namespace gpf;

namespace {

EngineConfig channel(int n, double width, double nu, BoundaryY by = BoundaryY::walls) {
  EngineConfig c;
  c.particles = n;
  c.width = width;
  c.boundary_y = by;
  c.length = M_PI * n / (4 * nu * width);
  return c;
}

double min_distance(const std::vector<DiskState>& d, const EngineConfig& c) {
  double best = 1e300;
  for (size_t i = 0; i < d.size(); ++i)
    for (size_t j = i + 1; j < d.size(); ++j) {
      double dx = d[i].x - d[j].x, dy = d[i].y - d[j].y;
      dx -= c.length * std::nearbyint(dx / c.length);
      if (c.boundary_y == BoundaryY::periodic) dy -= c.width * std::nearbyint(dy / c.width);
      best = std::min(best, std::hypot(dx, dy));
    }
  return best;
}

}  // namespace

class PlacementAtDensity : public ::testing::TestWithParam<double> {};

TEST_P(PlacementAtDensity, NoOverlapAndInsideTheWalls) {
  for (BoundaryY by : {BoundaryY::walls, BoundaryY::periodic}) {
    const EngineConfig c = channel(900, 31, GetParam(), by);
    const auto d = lattice_placement(c);
    ASSERT_EQ(d.size(), 900u);
    EXPECT_GE(min_distance(d, c), 1.0);
    for (const auto& p : d) {
      EXPECT_GE(p.x, 0.0);
      EXPECT_LT(p.x, c.length);
      if (by == BoundaryY::walls) {
        EXPECT_GE(p.y, 0.5);
        EXPECT_LE(p.y, c.width - 0.5);
      }
    }
  }
}

// From the paper's dilute end to 0.85, beyond random placement's jamming near 0.55.
INSTANTIATE_TEST_SUITE_P(Densities, PlacementAtDensity,
                         ::testing::Values(0.015, 0.3, 0.56, 0.7, 0.8, 0.85));

TEST(Placement, ImpossiblePackingIsRefusedWithTheCapacity) {
  const EngineConfig c = channel(900, 31, 0.905);
  EXPECT_LT(lattice_capacity(c), 900);
  try {
    lattice_placement(c);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("at most"), std::string::npos);
  }
}

TEST(Placement, SameSeedSameSitesOtherSeedOtherSites) {
  EngineConfig c = channel(500, 31, 0.3);
  const auto a = lattice_placement(c), b = lattice_placement(c);
  c.seed = 2;
  const auto o = lattice_placement(c);
  int same = 0, differ = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    same += a[i].x == b[i].x && a[i].y == b[i].y;
    differ += a[i].x != o[i].x || a[i].y != o[i].y;
  }
  EXPECT_EQ(same, 500);
  EXPECT_GT(differ, 0);
}

TEST(Maxwellian, ZeroMeanAndExactTemperature) {
  EngineConfig c = channel(2000, 31, 0.3);
  auto d = lattice_placement(c);
  draw_maxwellian(d, 2.5, 9);
  double mx = 0, my = 0, e = 0, m4 = 0;
  for (const auto& p : d) mx += p.vx, my += p.vy, e += p.vx * p.vx + p.vy * p.vy;
  EXPECT_NEAR(mx, 0, 1e-10);
  EXPECT_NEAR(my, 0, 1e-10);
  EXPECT_NEAR(e / (2 * d.size()), 2.5, 1e-12);
  for (const auto& p : d) m4 += std::pow(p.vx, 4);
  // Kurtosis of a Gaussian is 3; over 2000 draws its standard error is sqrt(24/2000) ~ 0.11.
  const double kurt = m4 / d.size() / (2.5 * 2.5);
  EXPECT_NEAR(kurt, 3.0, 0.45);
}
