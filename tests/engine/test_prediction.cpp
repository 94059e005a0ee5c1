// Event-time predictions: exact cases, the edge cases the event loop depends on, and random
// cases against a long-double reference.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "engine/prediction.hpp"

using namespace gpf;

TEST(PairCollisionTime, HeadOnPairMeetsWhenGapCloses) {
  // Centres 3 apart closing at speed 2: contact (distance 1) after 1.
  EXPECT_DOUBLE_EQ(pair_collision_time(3, 0, -2, 0), 1.0);
  EXPECT_DOUBLE_EQ(pair_collision_time(0, -3, 0, 2), 1.0);
}

TEST(PairCollisionTime, RecedingOrTangentialPairsNeverMeet) {
  EXPECT_EQ(pair_collision_time(3, 0, 2, 0), kNever);
  EXPECT_EQ(pair_collision_time(3, 0, 0, 5), kNever);  // b = 0: moving tangentially
}

TEST(PairCollisionTime, MissAndGraze) {
  EXPECT_EQ(pair_collision_time(5, 1.5, -1, 0), kNever);  // impact parameter 1.5 > d
  EXPECT_EQ(pair_collision_time(5, 1.0, -1, 0), kNever);  // exact graze: zero-time touch
  const double t = pair_collision_time(5, 0.999, -1, 0);  // just inside: collides
  EXPECT_NEAR(t, 5 - std::sqrt(1 - 0.999 * 0.999), 1e-12);
}

TEST(PairCollisionTime, OverlappingApproachingPairCollidesAtOnce) {
  EXPECT_EQ(pair_collision_time(0.9999999, 0, -1, 0), 0.0);
  EXPECT_EQ(pair_collision_time(0.9999999, 0, 1, 0), kNever);  // overlapping but separating
}

TEST(PairCollisionTime, CancellationFreeForNearContactAtHighSpeed) {
  // Gap 1e-12 closing at 1e3: t = 1e-15 to full relative precision. The textbook root
  // (-b - sqrt(D)) / a loses every digit here.
  const double t = pair_collision_time(1 + 1e-12, 0, -1e3, 0);
  const long double ref = (1e-12L + 0.0L) / 1e3L;
  EXPECT_NEAR(t / ref, 1.0, 1e-3);  // gap itself carries ~1e-4 relative round-off in 1+1e-12
  EXPECT_GT(t, 0.0);
}

TEST(PairCollisionTime, ScalesWithSpeedOverManyDecades) {
  for (double v : {1e-9, 1e-3, 1.0, 1e4, 1e9}) {
    EXPECT_NEAR(pair_collision_time(3, 0, -v, 0) * v, 2.0, 2.0 * 1e-14) << "speed " << v;
  }
}

TEST(PairCollisionTime, RandomCasesMatchLongDoubleRoot) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> pos(-4, 4), vel(-3, 3);
  int hits = 0;
  for (int k = 0; k < 20000; ++k) {
    const double dx = pos(rng), dy = pos(rng), vx = vel(rng), vy = vel(rng);
    if (dx * dx + dy * dy <= 1) continue;
    const double t = pair_collision_time(dx, dy, vx, vy);
    const long double b = (long double)dx * vx + (long double)dy * vy;
    const long double a = (long double)vx * vx + (long double)vy * vy;
    const long double c = (long double)dx * dx + (long double)dy * dy - 1;
    const long double disc = b * b - a * c;
    if (b >= 0 || disc <= 0) {
      EXPECT_EQ(t, kNever);
      continue;
    }
    ++hits;
    const long double ref = (-b - std::sqrt(disc)) / a;
    EXPECT_NEAR(t, (double)ref, 1e-12 * (1 + std::fabs((double)ref)));
  }
  EXPECT_GT(hits, 1000);  // the sample really exercised colliding pairs
}

TEST(WallTime, ReachesTheWallItMovesTowards) {
  EXPECT_DOUBLE_EQ(wall_time(2.0, -0.5, 0.5, 9.5), 3.0);
  EXPECT_DOUBLE_EQ(wall_time(2.0, 0.5, 0.5, 9.5), 15.0);
  EXPECT_EQ(wall_time(2.0, 0.0, 0.5, 9.5), kNever);
  EXPECT_EQ(wall_time(0.5 - 1e-15, -1.0, 0.5, 9.5), 0.0);  // round-off past the wall: now
}

TEST(GravityCrossing, LinearWithoutGravity) {
  const Crossing c = gravity_crossing(0.25, 0.5, 0.0, 0.0, 1.0);
  EXPECT_EQ(c.dir, +1);
  EXPECT_DOUBLE_EQ(c.time, 1.5);
  EXPECT_EQ(gravity_crossing(0.25, 0.0, 0.0, 0.0, 1.0).time, kNever);
}

// The two crossings side by side are those of linear_crossing, to the bit, for any signs of
// the velocities (0 included), for centres inside, on and a round-off outside the cell.
TEST(LinearCrossings, AgreeBitForBitWithOneAtATime) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> uni(-1, 1);
  const double specials[] = {0.0, -0.0, 1e-300, -1e-300, 1e300, kNever, -kNever};
  for (int trial = 0; trial < 100000; ++trial) {
    double v[2] = {3 * uni(rng), 3 * uni(rng)};
    double u[2] = {0.4 + 0.6 * uni(rng), 2.1 + 0.6 * uni(rng)};
    if (trial % 5 == 0) v[trial % 2] = specials[trial / 5 % 7];
    if (trial % 7 == 0) u[trial % 2] = trial % 2 ? 3.0 + 1e-15 : -1e-15;  // round-off outside
    if (trial % 11 == 0) u[0] = 1.0;                                      // on an edge
    const double ylo = trial % 3 ? 1.5 : -kNever, yhi = trial % 4 ? 3.0 : kNever;
    Crossing cx, cy;
    linear_crossings(u[0], u[1], v[0], v[1], 0.0, 1.0, ylo, yhi, cx, cy);
    const Crossing rx = linear_crossing(u[0], v[0], 0.0, 1.0);
    const Crossing ry = linear_crossing(u[1], v[1], ylo, yhi);
    ASSERT_EQ(std::memcmp(&cx.time, &rx.time, sizeof(double)), 0) << "trial " << trial;
    ASSERT_EQ(std::memcmp(&cy.time, &ry.time, sizeof(double)), 0) << "trial " << trial;
    ASSERT_EQ(cx.dir, rx.dir) << "trial " << trial;
    ASSERT_EQ(cy.dir, ry.dir) << "trial " << trial;
  }
}

TEST(GravityCrossing, TurnsBackBeforeTheUpstreamEdge) {
  // u = 0.5 - 0.5 t + t^2/2 never reaches 0 (apex at 0.375); leaves through 1 at the golden ratio.
  const Crossing c = gravity_crossing(0.5, -0.5, 1.0, 0.0, 1.0);
  EXPECT_EQ(c.dir, +1);
  EXPECT_NEAR(c.time, (1 + std::sqrt(5.0)) / 2, 1e-14);
}

TEST(GravityCrossing, ReachesTheUpstreamEdgeWhenFastEnough) {
  // 0.5 - 2 t + t^2/2 = 0 -> t = 2 - sqrt(3).
  const Crossing c = gravity_crossing(0.5, -2.0, 1.0, 0.0, 1.0);
  EXPECT_EQ(c.dir, -1);
  EXPECT_NEAR(c.time, 2 - std::sqrt(3.0), 1e-15);
}

TEST(GravityCrossing, ParticleThatJustEnteredThroughTheTopReturnsLater) {
  // Entered at u = hi moving down: it comes back through hi after -2 v / g, not at once.
  const Crossing c = gravity_crossing(1.0, -0.3, 2.0, 0.0, 1.0);
  EXPECT_EQ(c.dir, +1);
  EXPECT_NEAR(c.time, 0.3, 1e-15);
  // Same with the position a round-off above hi: still the later root.
  const Crossing r = gravity_crossing(1.0 + 1e-16, -0.3, 2.0, 0.0, 1.0);
  EXPECT_EQ(r.dir, +1);
  EXPECT_NEAR(r.time, 0.3, 1e-12);
}

TEST(GravityCrossing, RoundOffPastAnEdgeLeavesAtOnce) {
  EXPECT_EQ(gravity_crossing(1.0 + 1e-15, 0.5, 1.0, 0.0, 1.0).time, 0.0);
  const Crossing c = gravity_crossing(-1e-15, -0.5, 1.0, 0.0, 1.0);
  EXPECT_EQ(c.dir, -1);
  EXPECT_EQ(c.time, 0.0);
}

TEST(GravityCrossing, RandomFlightsHitTheReportedEdgeFirst) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> pos(0, 1), vel(-5, 5), grav(0.01, 10);
  for (int k = 0; k < 20000; ++k) {
    const double u = pos(rng), v = vel(rng), g = grav(rng);
    const Crossing c = gravity_crossing(u, v, g, 0.0, 1.0);
    ASSERT_EQ(c.dir == 1 || c.dir == -1, true);
    const double edge = c.dir > 0 ? 1.0 : 0.0;
    const long double at = u + (long double)v * c.time + 0.5L * g * c.time * c.time;
    EXPECT_NEAR((double)at, edge, 1e-11);
    // No earlier exit: sample the flight before c.time.
    for (int s = 1; s < 16; ++s) {
      const double ts = c.time * s / 16;
      const double us = u + v * ts + 0.5 * g * ts * ts;
      EXPECT_TRUE(us > -1e-12 && us < 1 + 1e-12) << u << " " << v << " " << g;
    }
  }
}
