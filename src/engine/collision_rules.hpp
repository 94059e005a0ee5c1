#pragma once
// Collision rules of PHYSICS.md: smooth disks with normal restitution, walls with normal and
// tangential restitution, and the TC model against inelastic collapse.

namespace gpf {

// Restitution actually used: elastic if either partner collided less than tc ago (Luding &
// McNamara 1998), so that no finite-time collapse can stall the run.
inline bool tc_makes_elastic(double now, double last_i, double last_j, double tc) {
  return now - last_i < tc || now - last_j < tc;
}

struct PairImpulse {
  double dvx, dvy;     // change of v_i; v_j changes by the opposite
  double energy_loss;  // kinetic energy lost, >= 0
};

// (dx, dy) = r_i - r_j at contact, (gx, gy) = v_i - v_j, sigma2 = d^2. The impulse is applied
// along the unnormalised separation divided by d^2 rather than a normalised contact vector: a
// normalisation by sqrt gave a steady energy gain of ~1e-16 per collision (ANCHORS.md).
inline PairImpulse pair_impulse(double dx, double dy, double gx, double gy, double e,
                                double sigma2 = 1.0) {
  const double gk = (dx * gx + dy * gy) / sigma2;  // g.k * |dr| / d, < 0 when approaching
  const double s = -0.5 * (1 + e) * gk;
  return {s * dx, s * dy, 0.25 * (1 - e * e) * gk * gk};
}

struct WallVelocity {
  double vx, vy;
};

// Wall at rest with its normal along y: c_y' = -e_w c_y, c_x' = beta_w c_x.
inline WallVelocity wall_bounce(double vx, double vy, double e_w, double beta_w) {
  return {beta_w * vx, -e_w * vy};
}

}  // namespace gpf
