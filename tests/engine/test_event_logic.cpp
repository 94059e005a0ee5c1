// The event loop on systems whose exact motion is known: free flight under gravity across many
// cells and periodic wraps, wall bounces, and first contacts against a brute-force prediction
// (no event lost at cell boundaries).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "engine/simulation.hpp"

using namespace gpf;

namespace {

EngineConfig box(double length, double width, BoundaryY by, double g) {
  EngineConfig c;
  c.length = length;
  c.width = width;
  c.boundary_y = by;
  c.gravity = g;
  c.e_n = c.e_w = 1;
  c.beta_w = 1;
  c.cell_size = 1;  // many cells: many crossings
  return c;
}

double wrap(double x, double L) {
  return x - L * std::floor(x / L);
}

}  // namespace

TEST(EventLogic, FreeFallAcrossCellsAndWrapsFollowsTheParabola) {
  // One disk starting upstream against gravity: it turns back, then falls through ~50 wraps. In
  // the lab frame: a frame that follows the disk would hide the crossings.
  EngineConfig c = box(10, 5, BoundaryY::walls, 1.0);
  c.comoving_frame = false;
  Simulation s(c, {{5.0, 2.5, -7.0, 0.0}});
  Snapshot snap;
  for (double t : {1.0, 6.9, 7.0, 7.1, 20.0, 33.3}) {
    s.advance_to(t);
    s.snapshot(snap);
    const double x = wrap(5.0 - 7.0 * t + 0.5 * t * t, 10);
    // Positions of size ~500 accumulated over ~1e3 crossings: a few ulp of 500 per step.
    EXPECT_NEAR(std::fmod(snap.x[0] - x + 15, 10) - 5, 0, 1e-9) << "t " << t;
    EXPECT_NEAR(snap.vx[0], -7.0 + t, 1e-12);
    EXPECT_EQ(snap.y[0], 2.5);
  }
  EXPECT_GT(s.counters().cell_crossings, 100u);
}

TEST(EventLogic, ElasticSmoothWallsReflectSpecularly) {
  // vy = 1 between centres at 0.5 and 4.5: a triangle wave of period 8.
  const EngineConfig c = box(10, 5, BoundaryY::walls, 0.0);
  Simulation s(c, {{1.0, 2.5, 0.3, 1.0}});
  Snapshot snap;
  for (double t = 0.7; t < 40; t += 3.1) {
    s.advance_to(t);
    s.snapshot(snap);
    const double phase = std::fmod(2.0 + t, 8.0);  // distance travelled from y = 0.5
    const double y = phase < 4 ? 0.5 + phase : 8.5 - phase;
    EXPECT_NEAR(snap.y[0], y, 1e-12) << t;
  }
  EXPECT_EQ(s.counters().wall_collisions, 9u);  // walls hit at t = 2, 6, ..., 34 (last sample 37.9)
}

TEST(EventLogic, InelasticRoughWallAppliesBothRestitutions) {
  EngineConfig c = box(10, 5, BoundaryY::walls, 0.0);
  c.e_w = 0.5;
  c.beta_w = 0.2;
  c.tc = 0;
  Simulation s(c, {{1.0, 1.5, 2.0, -1.0}});
  s.advance_to(1.5);  // wall at t = 1
  Snapshot snap;
  s.snapshot(snap);
  EXPECT_DOUBLE_EQ(snap.vx[0], 0.4);
  EXPECT_DOUBLE_EQ(snap.vy[0], 0.5);
  EXPECT_NEAR(snap.y[0], 0.5 + 0.25, 1e-15);
}

TEST(EventLogic, FirstContactMatchesBruteForceAcrossCellBoundaries) {
  // Two disks, random start, small cells (edge 1): the first collision the engine reports must
  // be the earliest contact over all periodic images, whatever cells the pair crosses on the
  // way. Gravity on: the pair motion stays linear, single-disk flights are parabolic.
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(0, 1), v(-3, 3);
  const double L = 7.3, W = 6.1;
  int checked = 0;
  for (int k = 0; k < 400; ++k) {
    const EngineConfig c = box(L, W, BoundaryY::periodic, k % 2 ? 1.0 : 0.0);
    const DiskState a{L * u(rng), W * u(rng), v(rng), v(rng)};
    const DiskState b{L * u(rng), W * u(rng), v(rng), v(rng)};
    double dx0 = a.x - b.x, dy0 = a.y - b.y;
    dx0 -= L * std::nearbyint(dx0 / L);
    dy0 -= W * std::nearbyint(dy0 / W);
    if (dx0 * dx0 + dy0 * dy0 < 1.01) continue;
    const double gx = a.vx - b.vx, gy = a.vy - b.vy;
    // Earliest root over the nearby images (speeds < 8.5, times < 20: |shift| < 170 / L).
    double best = 1e300;
    for (int ix = -30; ix <= 30; ++ix)
      for (int iy = -30; iy <= 30; ++iy) {
        const double dx = dx0 + ix * L, dy = dy0 + iy * W;
        const double bb = dx * gx + dy * gy, aa = gx * gx + gy * gy, cc = dx * dx + dy * dy - 1;
        const double disc = bb * bb - aa * cc;
        if (bb < 0 && disc > 0) best = std::min(best, (-bb - std::sqrt(disc)) / aa);
      }
    if (best > 20) continue;
    Simulation s(c, {a, b});
    s.advance_collisions(1);
    ASSERT_EQ(s.counters().pair_collisions, 1u);
    EXPECT_NEAR(s.time(), best, 1e-9 * (1 + best)) << "case " << k;
    ++checked;
  }
  EXPECT_GT(checked, 100);
}

TEST(EventLogic, HeadOnPairInAChannelSwapsVelocities) {
  const EngineConfig c = box(20, 5, BoundaryY::walls, 0.0);
  Simulation s(c, {{5.0, 2.5, 1.0, 0.0}, {9.0, 2.5, -1.0, 0.0}});
  s.advance_collisions(1);
  EXPECT_DOUBLE_EQ(s.time(), 1.5);  // gap 4 - 1 closing at 2
  Snapshot snap;
  s.snapshot(snap);
  EXPECT_DOUBLE_EQ(snap.vx[0], -1.0);
  EXPECT_DOUBLE_EQ(snap.vx[1], 1.0);
}

TEST(EventLogic, AdvanceByCollisionsReturnsWhenNoCollisionCanCome) {
  // One disk in a periodic box crosses cells forever and never collides: the call must return
  // (with no collision counted) instead of running for ever.
  EngineConfig c = box(10, 10, BoundaryY::periodic, 0.0);
  Simulation s(c, {{5.0, 5.0, 0.7, 0.3}});
  s.advance_collisions(1);
  EXPECT_EQ(s.counters().collisions(), 0u);
  EXPECT_GT(s.counters().cell_crossings, 1000000u);
  EXPECT_GT(s.time(), 0.0);
}
