#pragma once
// Collision rules (docs/model.md#disk-disk-collisions, #wall-collisions, #tc-model): smooth
// disks with normal restitution, walls with normal and tangential restitution, and the TC model
// against inelastic collapse.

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

// (dx, dy) = r_i - r_j at contact, (gx, gy) = v_i - v_j. The impulse runs along the separation
// divided by its computed square, |r|^2 (no sqrt): then an elastic collision conserves energy
// exactly whatever the round-off in the contact distance, while normalising by sqrt(|r|^2) or
// assuming |r| = d lets the energy random-walk (1e-12 after 1e4 collisions per disk, measured).
inline PairImpulse pair_impulse(double dx, double dy, double gx, double gy, double e) {
  const double gr = dx * gx + dy * gy;  // < 0 when approaching
  const double gk = gr / (dx * dx + dy * dy);
  const double s = -0.5 * (1 + e) * gk;
  return {s * dx, s * dy, 0.25 * (1 - e * e) * gk * gr};
}

struct WallVelocity {
  double vx, vy;
};

// Wall at rest with its normal along y: c_y' = -e_w c_y, c_x' = beta_w c_x.
inline WallVelocity wall_bounce(double vx, double vy, double e_w, double beta_w) {
  return {beta_w * vx, -e_w * vy};
}

}  // namespace gpf
