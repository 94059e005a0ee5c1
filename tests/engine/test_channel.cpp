// The gravity-driven channel: steady-state momentum and energy balances
// (docs/model.md#momentum-balance, #energy-balance), the frictionless elastic limit in which
// nothing balances gravity, and the TC model's switches (docs/model.md#tc-model).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <vector>

#include "engine/simulation.hpp"
#include "physics_support.hpp"

namespace gpf {
namespace {

using namespace physics_test;

// A moderately dense channel with rough walls: N = 300, W = 12 d, nu = 0.3 (L = 65 d),
// e_n = e_w = 0.9, beta_w = 0.5, g = 1. Measured: from rest-frame Maxwellian start the mean flow
// settles at U ~ 8.7 sqrt(g d) by t ~ 30; afterwards U fluctuates by ~0.2 and E / N by ~2 (out
// of 45) over times of ~10.
EngineConfig rough_channel(std::uint64_t seed) {
  return channel(300, 12, 0.3, 0.9, 0.5, seed);
}

constexpr double kWarmup = 100;   // > 3x the settling time
constexpr double kWindow = 1000;  // ~1e6 collisions
constexpr double kSampleEvery = 0.25;

struct SteadyWindow {
  double duration = 0;
  double n_g = 0;                   // N m g
  double px_start = 0, px_end = 0;  // total x-momentum at the ends of the window
  double e_start = 0, e_end = 0;    // kinetic energy at the ends
  double mean_cx = 0;               // time average (over snapshots) of the mean c_x
  double expected_px_end = 0;       // from the records: px_start + N g dt + wall impulses
  double wall_dpx = 0;              // x-momentum given by the walls (negative)
  double pair_loss = 0, wall_loss = 0;
  double gravity_work = 0;  // g * integral of P_x dt, exact from the records
};

SteadyWindow run_steady_window(const EngineConfig& c) {
  Simulation sim(c);
  const Snapshot start = snapshot_at(sim, kWarmup);
  BalanceTracker balance(c, start);
  sim.set_observer(&balance);
  SteadyWindow w;
  w.duration = kWindow;
  w.n_g = c.particles * c.gravity;
  w.px_start = totals(start).px;
  w.e_start = totals(start).kinetic;
  const int samples = static_cast<int>(kWindow / kSampleEvery);
  double sum_cx = 0;
  Snapshot s;
  for (int k = 1; k <= samples; ++k) {
    s = snapshot_at(sim, kWarmup + k * kSampleEvery);
    sum_cx += mean_vx(s);
  }
  balance.advance(s.time);
  w.mean_cx = sum_cx / samples;
  w.px_end = totals(s).px;
  w.e_end = totals(s).kinetic;
  w.expected_px_end = balance.px;
  w.wall_dpx = balance.wall_dpx;
  w.pair_loss = balance.pair_loss;
  w.wall_loss = balance.wall_loss;
  w.gravity_work = balance.gravity_work;
  return w;
}

// Round-off allowed in the exact balances below, relative to the gravity input over the window:
// ~1e6 collisions, each rounding a velocity of <~50 by eps (~1e-14 each), and ~1e5 wall
// increments of the running totals (~1e-12 each) add up to < 1e-12 of N g dt = 3e5 even with no
// cancellation. 1e-9 is far above that and far below any missing or misreported impulse (one
// wall collision takes ~(1 - beta_w) U ~ 4, i.e. 1e-5 of N g dt).
constexpr double kExactBalance = 1e-9;

TEST(Channel, WallsTakeGravityMomentumInSteadyState) {
  const SteadyWindow w = run_steady_window(rough_channel(1));
  const double input = w.n_g * w.duration;  // momentum gravity puts in
  // Exact identity, any time: P_x(t2) - P_x(t1) = N g (t2 - t1) + (wall impulses).
  EXPECT_NEAR(w.px_end, w.expected_px_end, kExactBalance * input);
  // Steady state: the walls take what gravity gives. The imbalance is the change of the stored
  // momentum N U over the window, ~N * 0.2 against N g * 1000: ~2e-4. A 1 % tolerance leaves
  // room for other seeds and still fails if the flow were not steady (accelerating by 1 % of g)
  // or the wall impulses were off by 1 %.
  const double ratio = -w.wall_dpx / input;
  if (verbose()) std::printf("wall momentum / (N g dt) = %.5f, U = %.3f\n", ratio, w.mean_cx);
  EXPECT_NEAR(ratio, 1.0, 0.01);
}

TEST(Channel, EnergyInputBalancesDissipation) {
  const SteadyWindow w = run_steady_window(rough_channel(2));
  const double losses = w.pair_loss + w.wall_loss;
  // Exact identity: E(t2) - E(t1) = g integral P_x dt - losses.
  EXPECT_NEAR(w.e_end, w.e_start + w.gravity_work - losses, kExactBalance * w.gravity_work);
  // Steady state: N m g <c_x> = pair loss rate + wall loss rate. The imbalance is the change of
  // the stored energy (~N * 2 against losses of ~N * 8.7 per unit time over 1000: ~2e-4) plus
  // the error of the snapshot average of c_x (4000 samples, 0.25 apart, of a signal that
  // varies over ~10: ~1e-4). Tolerance 1 %, as for the momentum.
  const double ratio = w.n_g * w.mean_cx / (losses / w.duration);
  if (verbose())
    std::printf("N g <c_x> / loss rate = %.5f (pair %.3f, wall %.3f of the loss)\n", ratio,
                w.pair_loss / losses, w.wall_loss / losses);
  EXPECT_NEAR(ratio, 1.0, 0.01);
  // Both channels dissipate: inelastic pairs and rough, inelastic walls.
  EXPECT_GT(w.pair_loss, 0.05 * losses);
  EXPECT_GT(w.wall_loss, 0.05 * losses);
}

// Counts what the frictionless elastic limit must not do.
class SmoothElasticWallWatch : public CollisionObserver {
 public:
  void on_collision(const CollisionRecord& c) override {
    if (c.kind == CollisionKind::pair) {
      if (c.energy_loss != 0) ++lossy_pairs;
      return;
    }
    ++walls;
    if (c.dpx != 0) ++walls_changing_cx;
    if (c.energy_loss < 0) ++negative_wall_losses;
    most_negative_wall_loss = std::min(most_negative_wall_loss, c.energy_loss);
    wall_loss += c.energy_loss;
    wall_dpy += c.dpy;
    wall_dpy_abs += std::abs(c.dpy);
  }
  std::uint64_t walls = 0, walls_changing_cx = 0, lossy_pairs = 0, negative_wall_losses = 0;
  double wall_loss = 0, wall_dpy = 0, wall_dpy_abs = 0;
  double most_negative_wall_loss = 0;
};

// beta_w = 1, e_w = e_n = 1: nothing opposes gravity, so the flow accelerates freely.
EngineConfig smooth_elastic_channel() {
  return channel(300, 12, 0.3, 1.0, 1.0, 4);
}

TEST(Channel, SmoothElasticWallsTakeNoMomentum) {
  const EngineConfig c = smooth_elastic_channel();
  Simulation sim(c);
  Snapshot s0;
  sim.snapshot(s0);
  const Totals start = totals(s0);
  SmoothElasticWallWatch watch;
  sim.set_observer(&watch);
  const double t = 50;
  const Totals end = totals(snapshot_at(sim, t));
  const double n_g = c.particles * c.gravity;
  EXPECT_GT(watch.walls, 1000u);
  EXPECT_EQ(watch.walls_changing_cx, 0u) << "a smooth wall changed c_x";
  EXPECT_EQ(watch.lossy_pairs, 0u) << "an elastic pair collision lost energy";
  // The wall loss is 0.5 (v^2 - v'^2) with |v'| = |v|: zero up to the rounding of v^2
  // (~eps v^2 ~ 1e-13 per collision at v ~ 50), so the sum stays far below 1e-6.
  EXPECT_LT(std::abs(watch.wall_loss), 1e-6);
  // P_x grows exactly as N g t, the energy as g (P_x0 t + N g t^2 / 2). Round-off: ~eps per
  // velocity update, < 1e-12 of N g t (see kExactBalance).
  const double n_g_t = n_g * t;
  EXPECT_NEAR((end.px - start.px) / n_g_t, 1.0, 1e-12);
  const double work = c.gravity * (start.px * t + 0.5 * n_g * t * t);
  EXPECT_NEAR((end.kinetic - start.kinetic) / work, 1.0, 1e-12);
  // Only the walls change P_y (pair impulses cancel); they do reflect c_y.
  EXPECT_GT(watch.wall_dpy_abs, 0.0);
  EXPECT_NEAR(end.py, start.py + watch.wall_dpy, 1e-12 * watch.wall_dpy_abs);
}

// CollisionRecord::energy_loss is documented ">= 0". Computed as 0.5 (v^2 - v'^2), an elastic
// wall collision (beta_w = 1, e_w = 1) gives the difference of two equal numbers rounded
// differently, and about half of such records reported -1e-13 or so (found by this test, fixed
// in the engine by writing the loss as 0.5 ((1 - beta_w^2) c_x^2 + (1 - e^2) c_y^2)).
TEST(Channel, ElasticWallCollisionsNeverReportNegativeLoss) {
  const EngineConfig c = smooth_elastic_channel();
  Simulation sim(c);
  SmoothElasticWallWatch watch;
  sim.set_observer(&watch);
  sim.advance_to(50);
  EXPECT_GT(watch.walls, 1000u);
  EXPECT_EQ(watch.negative_wall_losses, 0u)
      << "of " << watch.walls << " wall collisions reported a negative loss, down to "
      << watch.most_negative_wall_loss;
}

// Follows the TC rule's inputs: which collisions had a participant that never collided before.
class TcWatch : public CollisionObserver {
 public:
  explicit TcWatch(const EngineConfig& c) : config_(c), collided_(c.particles, false) {}
  void on_collision(const CollisionRecord& c) override {
    ++collisions;
    const bool pair = c.kind == CollisionKind::pair;
    const bool first = !collided_[c.i] && (!pair || !collided_[c.j]);
    if (first) ++first_contacts;
    collided_[c.i] = true;
    if (pair) collided_[c.j] = true;
    if (c.tc_elastic) {
      ++tc_elastic;
      if (pair && c.energy_loss != 0) ++tc_elastic_pairs_with_loss;
      if (!pair) check_tc_wall(c);
    } else if (c.energy_loss <= 0 && pair) {
      ++inelastic_pairs_without_loss;
    }
  }
  std::uint64_t collisions = 0, tc_elastic = 0, first_contacts = 0;
  std::uint64_t tc_elastic_pairs_with_loss = 0, inelastic_pairs_without_loss = 0;
  double worst_tc_wall_error = 0;

 private:
  // A TC-elastic wall collision keeps c_y' = -c_y but still scales c_x by beta_w, so its loss is
  // 0.5 (1 - beta_w^2) c_x^2 alone.
  void check_tc_wall(const CollisionRecord& c) {
    const double beta = config_.beta_w;
    const double vx = -c.dpx / (1 - beta), vy = -c.dpy / 2;
    const double expected = 0.5 * (1 - beta * beta) * vx * vx;
    worst_tc_wall_error =
        std::max(worst_tc_wall_error, std::abs(c.energy_loss - expected) / (vx * vx + vy * vy));
  }
  EngineConfig config_;
  std::vector<bool> collided_;
};

TEST(Channel, HugeTcMakesEveryRepeatCollisionElastic) {
  // tc = 1e3 exceeds the run: every collision after a participant's first is elastic. A disk
  // that never collided has no previous collision (docs/model.md#tc-model: elastic if either
  // partner's previous collision happened less than t_c before), so a collision in which no
  // participant had collided before keeps e_n: those are counted separately (at most N).
  EngineConfig c = rough_channel(5);
  c.tc = 1e3;
  Simulation sim(c);
  TcWatch watch(c);
  sim.set_observer(&watch);
  sim.advance_to(30);
  const Counters& k = sim.counters();
  if (verbose())
    std::printf("collisions %llu, TC-elastic %llu, first contacts %llu\n",
                static_cast<unsigned long long>(k.collisions()),
                static_cast<unsigned long long>(k.tc_elastic),
                static_cast<unsigned long long>(watch.first_contacts));
  EXPECT_GT(k.collisions(), 10000u);
  EXPECT_LE(watch.first_contacts, static_cast<std::uint64_t>(c.particles));
  EXPECT_EQ(k.tc_elastic, k.collisions() - watch.first_contacts);
  EXPECT_EQ(watch.tc_elastic, k.tc_elastic);
  EXPECT_EQ(watch.tc_elastic_pairs_with_loss, 0u);
  EXPECT_LE(watch.worst_tc_wall_error, 1e-12) << "TC must not switch off beta_w";
}

TEST(Channel, ZeroTcNeverActs) {
  // tc = 0: "less than 0 ago" never holds, even for simultaneous collisions.
  EngineConfig c = channel(300, 15, 0.56, 0.8, 0.9, 6);
  c.tc = 0;
  Simulation sim(c);
  TcWatch watch(c);
  sim.set_observer(&watch);
  sim.advance_to(30);
  EXPECT_GT(sim.counters().collisions(), 10000u);
  EXPECT_EQ(sim.counters().tc_elastic, 0u);
  EXPECT_EQ(watch.tc_elastic, 0u);
  EXPECT_EQ(watch.inelastic_pairs_without_loss, 0u) << "an inelastic pair collision lost nothing";
}

}  // namespace
}  // namespace gpf
