#pragma once
// Helpers shared by the physics tests (invariants, hard-disk theory, channel). Everything here
// is computed from snapshots and collision records with code of its own, so that the tests do
// not lean on the engine's bookkeeping.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <initializer_list>
#include <limits>
#include <numeric>
#include <vector>

#include "engine/config.hpp"
#include "engine/simulation.hpp"

namespace gpf::physics_test {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kEps = std::numeric_limits<double>::epsilon();
inline constexpr double kInf = std::numeric_limits<double>::infinity();

// Square box, periodic in x and y, no gravity, TC off: the textbook hard-disk fluid.
inline EngineConfig periodic_box(int particles, double nu, double e_n, std::uint64_t seed) {
  EngineConfig c;
  c.particles = particles;
  c.boundary_y = BoundaryY::periodic;
  c.gravity = 0;
  c.e_n = e_n;
  c.e_w = e_n;
  c.beta_w = 1;
  c.tc = 0;
  c.seed = seed;
  c.temperature = 1;
  const double area = particles * kPi / (4 * nu);
  c.length = std::sqrt(area);
  c.width = c.length;
  return c;
}

// Channel between walls at y = 0 and y = W, periodic along x, gravity g = 1 along +x, with L set
// from the area fraction as in docs/model.md#channel-geometry: nu = N pi / (4 L W).
inline EngineConfig channel(int particles, double width, double nu, double e_n, double beta_w,
                            std::uint64_t seed) {
  EngineConfig c;
  c.particles = particles;
  c.width = width;
  c.length = particles * kPi / (4 * nu * width);
  c.boundary_y = BoundaryY::walls;
  c.gravity = 1;
  c.e_n = e_n;
  c.e_w = e_n;
  c.beta_w = beta_w;
  c.seed = seed;
  return c;
}

// Set GPF_TEST_VERBOSE=1 to print the measured values behind each physics check.
inline bool verbose() {
  return std::getenv("GPF_TEST_VERBOSE") != nullptr;
}

inline double area_fraction(const EngineConfig& c) {
  return c.particles * kPi / (4 * c.length * c.width);
}

inline double min_image(double d, double period) {
  return d - period * std::nearbyint(d / period);
}

struct Totals {
  double px = 0, py = 0, kinetic = 0;
};

inline Totals totals(const Snapshot& s) {
  Totals t;
  for (size_t i = 0; i < s.vx.size(); ++i) {
    t.px += s.vx[i];
    t.py += s.vy[i];
    t.kinetic += 0.5 * (s.vx[i] * s.vx[i] + s.vy[i] * s.vy[i]);
  }
  return t;
}

inline double mean_vx(const Snapshot& s) {
  return std::accumulate(s.vx.begin(), s.vx.end(), 0.0) / static_cast<double>(s.vx.size());
}

inline Snapshot snapshot_at(Simulation& sim, double t) {
  sim.advance_to(t);
  Snapshot s;
  sim.snapshot(s);
  return s;
}

// Mean and standard error of the mean of block values, treated as independent samples (the
// blocks are chosen much longer than the correlation time of what they average).
struct MeanAndError {
  double mean = 0, error = 0;
};

inline MeanAndError mean_and_error(const std::vector<double>& blocks) {
  const double n = static_cast<double>(blocks.size());
  const double mean = std::accumulate(blocks.begin(), blocks.end(), 0.0) / n;
  double var = 0;
  for (double b : blocks) var += (b - mean) * (b - mean);
  var /= (n - 1);
  return {mean, std::sqrt(var / n)};
}

// Least-squares straight line y = a + b x.
struct Line {
  double intercept = 0, slope = 0;
  double at(double x) const { return intercept + slope * x; }
};

inline Line fit_line(const std::vector<double>& x, const std::vector<double>& y) {
  const double n = static_cast<double>(x.size());
  const double mx = std::accumulate(x.begin(), x.end(), 0.0) / n;
  const double my = std::accumulate(y.begin(), y.end(), 0.0) / n;
  double sxy = 0, sxx = 0;
  for (size_t k = 0; k < x.size(); ++k) {
    sxy += (x[k] - mx) * (y[k] - my);
    sxx += (x[k] - mx) * (x[k] - mx);
  }
  const double b = sxy / sxx;
  return {my - b * mx, b};
}

// Henderson (1975) contact value of the hard-disk pair correlation.
inline double g0_henderson(double nu) {
  return (1 - 7 * nu / 16) / ((1 - nu) * (1 - nu));
}

// Henderson's equation of state, Z = PA / (N T) = 1 + 2 nu g0 = (1 + nu^2 / 8) / (1 - nu)^2.
inline double z_henderson(double nu) {
  return (1 + nu * nu / 8) / ((1 - nu) * (1 - nu));
}

// Luding (PRE 63, 042201, 2001), fluid branch: Henderson's g0 with a fourth-order correction,
// g4 = g0 - nu^3 / (2^7 (1 - nu)^4), Z = 1 + 2 nu g4.
inline double z_luding_fluid(double nu) {
  const double q = (1 - nu) * (1 - nu);
  return 1 + 2 * nu * (g0_henderson(nu) - nu * nu * nu / (128 * q * q));
}

// Enskog collision frequency per particle in 2D: omega = 2 sqrt(pi) n d g sqrt(T / m).
inline double enskog_collision_rate(double number_density, double contact_value, double t) {
  return 2 * std::sqrt(kPi) * number_density * contact_value * std::sqrt(t);
}

// Forwards every record to several observers (the engine takes one).
class ObserverFanout : public CollisionObserver {
 public:
  ObserverFanout(std::initializer_list<CollisionObserver*> observers) : observers_(observers) {}
  void on_collision(const CollisionRecord& c) override {
    for (CollisionObserver* o : observers_) o->on_collision(c);
  }

 private:
  std::vector<CollisionObserver*> observers_;
};

// Total momentum and energy as they must be, followed from the collision records alone: between
// events every disk gains g per unit time along x, a pair collision exchanges momentum and loses
// its recorded energy, a wall collision changes the momentum by its recorded impulse. Gravity
// does work g P_x per unit time, integrated exactly (P_x is linear in t between wall events).
class BalanceTracker : public CollisionObserver {
 public:
  BalanceTracker(const EngineConfig& config, const Snapshot& start)
      : g_(config.gravity), n_g_(config.particles * config.gravity), t_(start.time) {
    const Totals t0 = totals(start);
    px = t0.px;
    py = t0.py;
    initial_energy = t0.kinetic;
  }

  void on_collision(const CollisionRecord& c) override {
    ++records;
    if (c.kind == CollisionKind::pair) {
      ++pairs;
      pair_loss += c.energy_loss;
      return;
    }
    ++walls;
    advance(c.time);
    px += c.dpx;
    py += c.dpy;
    wall_dpx += c.dpx;
    wall_dpy += c.dpy;
    wall_loss += c.energy_loss;
  }

  // Brings the expected totals to time t (no record may follow before t).
  void advance(double t) {
    const double dt = t - t_;
    gravity_work += g_ * (px * dt + 0.5 * n_g_ * dt * dt);
    px += n_g_ * dt;
    t_ = t;
  }

  double expected_energy() const { return initial_energy + gravity_work - pair_loss - wall_loss; }

  double px = 0, py = 0;      // expected total momentum at the last advance()
  double initial_energy = 0;  // kinetic energy at the start
  double gravity_work = 0;    // g * integral of P_x dt since the start
  double pair_loss = 0, wall_loss = 0;
  double wall_dpx = 0, wall_dpy = 0;  // momentum given by the walls
  std::uint64_t records = 0, pairs = 0, walls = 0;

 private:
  double g_;
  double n_g_;  // N g: rate of growth of P_x between wall events
  double t_;
};

}  // namespace gpf::physics_test
