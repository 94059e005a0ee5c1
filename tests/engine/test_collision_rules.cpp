// Collision rules against their defining properties (docs/model.md#disk-disk-collisions,
// #wall-collisions, #tc-model).
#include <gtest/gtest.h>

#include <random>

#include "engine/collision_rules.hpp"

using namespace gpf;

TEST(PairImpulse, ElasticHeadOnCollisionExchangesVelocities) {
  // i at +x of j, i moving left at 1, j at rest: i stops, j takes the velocity.
  const PairImpulse p = pair_impulse(1, 0, -1, 0, 1.0);
  EXPECT_DOUBLE_EQ(-1 + p.dvx, 0.0);
  EXPECT_DOUBLE_EQ(0 - p.dvx, -1.0);
  EXPECT_DOUBLE_EQ(p.energy_loss, 0.0);
}

TEST(PairImpulse, ConservesMomentumReversesNormalVelocityAndLosesTheStatedEnergy) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1), ee(0.05, 1.0);
  for (int k = 0; k < 1000; ++k) {
    const double phi = 3.14159265358979 * u(rng);
    const double kx = std::cos(phi), ky = std::sin(phi);  // unit separation (contact)
    double vix = u(rng), viy = u(rng), vjx = u(rng), vjy = u(rng);
    double gk = (vix - vjx) * kx + (viy - vjy) * ky;
    if (gk >= 0) std::swap(vix, vjx), std::swap(viy, vjy), gk = -gk;
    if (gk >= 0) continue;
    const double e = ee(rng);
    const double e0 = 0.5 * (vix * vix + viy * viy + vjx * vjx + vjy * vjy);
    const PairImpulse p = pair_impulse(kx, ky, vix - vjx, viy - vjy, e);
    const double ax = vix + p.dvx, ay = viy + p.dvy, bx = vjx - p.dvx, by = vjy - p.dvy;
    EXPECT_NEAR(ax + bx, vix + vjx, 1e-15);  // momentum: exact up to one rounding
    EXPECT_NEAR(ay + by, viy + vjy, 1e-15);
    EXPECT_NEAR((ax - bx) * kx + (ay - by) * ky, -e * gk, 1e-14);  // g'.k = -e g.k
    EXPECT_NEAR((ax - bx) * -ky + (ay - by) * kx,                  // tangential unchanged
                (vix - vjx) * -ky + (viy - vjy) * kx, 1e-14);
    const double e1 = 0.5 * (ax * ax + ay * ay + bx * bx + by * by);
    EXPECT_NEAR(e0 - e1, p.energy_loss, 1e-14);
    EXPECT_NEAR(p.energy_loss, 0.25 * (1 - e * e) * gk * gk, 1e-15);
  }
}

TEST(WallBounce, NormalAndTangentialRestitution) {
  const WallVelocity v = wall_bounce(2.0, -3.0, 0.8, 0.1);
  EXPECT_DOUBLE_EQ(v.vx, 0.2);
  EXPECT_DOUBLE_EQ(v.vy, 2.4);
  const WallVelocity s = wall_bounce(2.0, -3.0, 1.0, 1.0);  // smooth elastic wall: specular
  EXPECT_DOUBLE_EQ(s.vx, 2.0);
  EXPECT_DOUBLE_EQ(s.vy, 3.0);
}

TEST(TcModel, ElasticOnlyWhenAPartnerCollidedWithinTc) {
  EXPECT_TRUE(tc_makes_elastic(1.0, 1.0 - 5e-6, -1e300, 1e-5));
  EXPECT_TRUE(tc_makes_elastic(1.0, -1e300, 1.0 - 5e-6, 1e-5));
  EXPECT_FALSE(tc_makes_elastic(1.0, 1.0 - 2e-5, 1.0 - 3e-5, 1e-5));
  EXPECT_FALSE(tc_makes_elastic(1.0, 1.0, 1.0, 0.0));  // tc = 0 switches the model off
}

TEST(PairImpulse, ElasticCollisionConservesEnergyWhateverTheContactRoundOff) {
  // Contact vectors 1e-9 off unit length (far worse than event round-off): energy must still be
  // conserved to a few ulp, which dividing by the assumed d^2 would miss by ~1e-9.
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 1000; ++k) {
    const double phi = 3.14159265358979 * u(rng), stretch = 1 + 1e-9 * u(rng);
    const double kx = stretch * std::cos(phi), ky = stretch * std::sin(phi);
    const double gx = u(rng), gy = u(rng);
    if (gx * kx + gy * ky >= 0) continue;
    const PairImpulse p = pair_impulse(kx, ky, gx, gy, 1.0);
    // Relative velocity after: g + 2 dv (each partner gets +-dv).
    const double ax = gx + 2 * p.dvx, ay = gy + 2 * p.dvy;
    EXPECT_NEAR(ax * ax + ay * ay, gx * gx + gy * gy, 1e-15 * 8);
    EXPECT_EQ(p.energy_loss, 0.0);
  }
}
