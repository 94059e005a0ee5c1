// Invariants of the dynamics, checked independently of the engine's own bookkeeping: brute-force
// overlap and placement checks on snapshots, momentum and energy followed from the collision
// records (physics_support.hpp), every collision record checked against the collision rules,
// and bit-for-bit determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "engine/simulation.hpp"
#include "physics_support.hpp"

namespace gpf {
namespace {

using namespace physics_test;

// Tolerances shared by the tests below.
// Contact distance: positions carry a relative round-off of ~1e-16 (coordinates up to ~1e2:
// ~1e-14 absolute), and the cancellation-free root keeps |r| at contact at that level even for
// grazing collisions (d|r|/dt -> 0 there). Event times are absolute, though: a contact time t
// is rounded to ulp(t) ~ 1e-16 t, which moves the pair by |g_ij| ulp(t). In the dilute run
// (t ~ 4e3, |g_ij| ~ 3) that is ~1e-12 d, and ~1.2e-12 is what we see. 1e-9 d is three orders
// above that for every run here, while a missed or late collision overlaps by ~v dt ~ 1e-3..1 d.
constexpr double kContactTolerance = 1e-9;
// Wall contact: the engine places the centre exactly on the wall line; 1e-12 allows the ulp of
// W - 0.5 and nothing else.
constexpr double kWallTolerance = 1e-12;
// Relations that follow from one collision's own numbers (impulse along the separation, energy
// loss from the impulse) involve a handful of roundings: a few eps, so 1e-12 is generous.
constexpr double kRecordTolerance = 1e-12;

// Smallest centre-to-centre distance over all pairs (O(N^2), minimum image in x, and in y when
// periodic). Independent of the engine's cells.
double min_pair_distance(const Snapshot& s, bool periodic_y) {
  double best2 = kInf;
  const size_t n = s.x.size();
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j) {
      const double dx = min_image(s.x[i] - s.x[j], s.length);
      double dy = s.y[i] - s.y[j];
      if (periodic_y) dy = min_image(dy, s.width);
      best2 = std::min(best2, dx * dx + dy * dy);
    }
  return std::sqrt(best2);
}

// Checks every collision record against the rules of docs/model.md (#disk-disk-collisions,
// #wall-collisions, #tc-model) and keeps the worst deviation of each kind (so that a failure
// reports a number instead of a million lines).
class RecordChecker : public CollisionObserver {
 public:
  explicit RecordChecker(const EngineConfig& c) : config_(c), last_collision_(c.particles, -kInf) {}

  void on_collision(const CollisionRecord& r) override {
    ++records;
    if (r.time < last_time_) ++time_reversals;
    last_time_ = r.time;
    if (r.energy_loss < 0) ++negative_losses;
    check_tc_rule(r);
    const bool elastic = r.tc_elastic;
    if (r.kind == CollisionKind::pair) {
      ++pairs;
      check_pair(r, elastic ? 1.0 : config_.e_n);
    } else {
      ++walls;
      check_wall(r, elastic ? 1.0 : config_.e_w);
    }
    if (r.tc_elastic) ++tc_elastic;
  }

  std::uint64_t records = 0, pairs = 0, walls = 0, tc_elastic = 0;
  std::uint64_t time_reversals = 0, negative_losses = 0, bad_indices = 0;
  std::uint64_t not_approaching = 0;          // pair impulse not along +r_ij
  std::uint64_t wrong_wall_direction = 0;     // wall impulse not pointing into the channel
  std::uint64_t wall_tangential_changed = 0;  // beta_w = 1 but dpx != 0
  std::uint64_t tc_mismatches = 0;            // tc_elastic disagrees with our own TC clock
  std::uint64_t first_contacts = 0;           // no participant had collided before
  double max_contact_error = 0;               // | |r_ij| - d |
  double max_misalignment = 0;                // |r x dp| / (|r| |dp|)
  double max_pair_loss_error = 0;             // relative to |dp|^2
  double max_wall_loss_error = 0;             // relative to the pre-collision v^2
  double max_wall_offset = 0;                 // centre distance from its wall line

 private:
  // The TC rule with clocks of our own: elastic iff a participant collided less than tc ago; a
  // disk that never collided has no recent collision. Flagged only where it changes something
  // (restitution < 1: e_n for pairs, e_w for walls).
  void check_tc_rule(const CollisionRecord& r) {
    const int n = config_.particles;
    const bool pair = r.kind == CollisionKind::pair;
    if (r.i < 0 || r.i >= n || (pair && (r.j < 0 || r.j >= n || r.j == r.i)) ||
        (!pair && r.j != -1)) {
      ++bad_indices;
      return;
    }
    const double last_i = last_collision_[r.i];
    const double last_j = pair ? last_collision_[r.j] : -kInf;
    const double e = pair ? config_.e_n : config_.e_w;
    const bool expected = e < 1 && (r.time - last_i < config_.tc || r.time - last_j < config_.tc);
    if (expected != r.tc_elastic) ++tc_mismatches;
    if (last_i == -kInf && last_j == -kInf) ++first_contacts;
    last_collision_[r.i] = r.time;
    if (pair) last_collision_[r.j] = r.time;
  }

  void check_pair(const CollisionRecord& r, double e) {
    const double r2 = r.dx * r.dx + r.dy * r.dy;
    const double dp2 = r.dpx * r.dpx + r.dpy * r.dpy;
    max_contact_error = std::max(max_contact_error, std::abs(std::sqrt(r2) - 1.0));
    // Approaching before: the impulse on i points from j to i.
    if (!(r.dx * r.dpx + r.dy * r.dpy > 0)) ++not_approaching;
    if (dp2 > 0)
      max_misalignment =
          std::max(max_misalignment, std::abs(r.dx * r.dpy - r.dy * r.dpx) / std::sqrt(r2 * dp2));
    // |dp| = (1 + e)/2 |g_n| and loss = (1 - e^2)/4 g_n^2, so loss = (1 - e)/(1 + e) |dp|^2.
    if (dp2 > 0) {
      const double expected = (1 - e) / (1 + e) * dp2 / r2;
      max_pair_loss_error = std::max(max_pair_loss_error, std::abs(r.energy_loss - expected) / dp2);
    }
  }

  void check_wall(const CollisionRecord& r, double e) {
    const bool low = r.kind == CollisionKind::wall_low;
    const double line = low ? 0.5 : config_.width - 0.5;
    max_wall_offset = std::max(max_wall_offset, std::abs(r.y - line));
    if (low ? !(r.dpy > 0) : !(r.dpy < 0)) ++wrong_wall_direction;
    if (r.dx != 0 || r.dy != 0) ++bad_indices;
    const double beta = config_.beta_w;
    if (beta == 1) {
      if (r.dpx != 0) ++wall_tangential_changed;
      return;  // the pre-collision c_x cannot be recovered from the record
    }
    // c_x' = beta c_x and c_y' = -e c_y give back the pre-collision velocity from the impulse.
    const double vx = -r.dpx / (1 - beta), vy = -r.dpy / (1 + e);
    const double v2 = vx * vx + vy * vy;
    const double expected = 0.5 * ((1 - beta * beta) * vx * vx + (1 - e * e) * vy * vy);
    if (v2 > 0)
      max_wall_loss_error = std::max(max_wall_loss_error, std::abs(r.energy_loss - expected) / v2);
  }

  EngineConfig config_;
  std::vector<double> last_collision_;
  double last_time_ = -kInf;
};

void expect_records_obey_rules(const RecordChecker& c, const Simulation& sim) {
  if (verbose())
    std::printf(
        "t %.6g contact %.3g misalign %.3g pair loss %.3g wall loss %.3g wall %.3g "
        "first %llu tc %llu of %llu\n",
        sim.time(), c.max_contact_error, c.max_misalignment, c.max_pair_loss_error,
        c.max_wall_loss_error, c.max_wall_offset, static_cast<unsigned long long>(c.first_contacts),
        static_cast<unsigned long long>(c.tc_elastic), static_cast<unsigned long long>(c.records));
  EXPECT_EQ(c.bad_indices, 0u);
  EXPECT_EQ(c.time_reversals, 0u) << "collision records out of time order";
  EXPECT_EQ(c.negative_losses, 0u) << "a collision reported a negative energy loss";
  EXPECT_LE(c.max_contact_error, kContactTolerance) << "pair collision not at contact";
  EXPECT_EQ(c.not_approaching, 0u) << "pair collided while not approaching";
  EXPECT_LE(c.max_misalignment, kRecordTolerance) << "pair impulse not along the separation";
  EXPECT_LE(c.max_pair_loss_error, kRecordTolerance) << "pair energy loss != (1-e)/(1+e) dp^2";
  EXPECT_LE(c.max_wall_offset, kWallTolerance) << "wall collision away from the wall line";
  EXPECT_EQ(c.wrong_wall_direction, 0u) << "wall impulse points out of the channel";
  EXPECT_EQ(c.wall_tangential_changed, 0u) << "smooth wall (beta_w = 1) changed c_x";
  EXPECT_LE(c.max_wall_loss_error, kRecordTolerance) << "wall energy loss inconsistent";
  EXPECT_EQ(c.tc_mismatches, 0u) << "tc_elastic disagrees with the TC rule";
  // The engine's counters agree with what it reported.
  EXPECT_EQ(sim.counters().pair_collisions, c.pairs);
  EXPECT_EQ(sim.counters().wall_collisions, c.walls);
  EXPECT_EQ(sim.counters().tc_elastic, c.tc_elastic);
}

// What a run looked like over all its snapshots. Deviations of the totals from the record-based
// expectation are kept as ratios to their round-off bound (must stay <= 1).
struct TrajectoryReport {
  int snapshots = 0;
  double min_distance = kInf;
  double worst_wall_excursion = 0;  // centre beyond [0.5, W - 0.5] (walls only)
  int outside_box = 0;              // coordinate outside [0, L] (or [0, W] when periodic)
  double worst_momentum_ratio = 0;  // |P - P_expected| / bound
  double worst_energy_ratio = 0;    // |E - E_expected| / bound
  double worst_momentum_error = 0, worst_energy_error = 0;
};

// Worst-case round-off bounds, linear in the number of floating-point updates (no cancellation of
// errors assumed). Each collision updates two velocities, each crossing, stale event or sync one
// flight (twice per disk at a snapshot: sync and a possible re-centring of the co-moving frame);
// each update of a velocity errs by at most ~eps |v| (|v| <= v_bound), of a disk's energy
// by ~eps v_bound^2, and each increment of a running total by eps times the total.
struct RoundOffBound {
  double momentum = 0, energy = 0;
};

RoundOffBound round_off_bound(const Simulation& sim, const BalanceTracker& balance, int syncs,
                              double v_bound, double momentum_scale, double energy_scale) {
  const Counters& k = sim.counters();
  const double updates = 2.0 * k.pair_collisions + k.wall_collisions + k.cell_crossings +
                         k.stale_events + 2.0 * syncs * sim.size();  // sync + frame re-centring
  const double increments = static_cast<double>(balance.records) + sim.size();
  RoundOffBound b;
  b.momentum = 8 * kEps * (updates * v_bound + increments * momentum_scale);
  b.energy = 8 * kEps * (updates * v_bound * v_bound + increments * energy_scale);
  return b;
}

void check_placement(const Snapshot& s, bool periodic_y, TrajectoryReport& r) {
  for (size_t i = 0; i < s.x.size(); ++i) {
    if (!(s.x[i] >= 0 && s.x[i] <= s.length)) ++r.outside_box;
    if (periodic_y) {
      if (!(s.y[i] >= 0 && s.y[i] <= s.width)) ++r.outside_box;
    } else {
      const double beyond = std::max(0.5 - s.y[i], s.y[i] - (s.width - 0.5));
      r.worst_wall_excursion = std::max(r.worst_wall_excursion, beyond);
    }
  }
}

// Advances the run with `step(k)` for k = 1..snapshots and checks every snapshot: distances,
// placement, and momentum and energy against the record-based balance.
TrajectoryReport follow(Simulation& sim, BalanceTracker& balance, int snapshots,
                        const std::function<void(int)>& step) {
  TrajectoryReport r;
  const bool periodic_y = sim.config().boundary_y == BoundaryY::periodic;
  Snapshot s;
  double max_energy = balance.initial_energy;
  for (int k = 1; k <= snapshots; ++k) {
    step(k);
    sim.snapshot(s);
    balance.advance(s.time);
    ++r.snapshots;
    r.min_distance = std::min(r.min_distance, min_pair_distance(s, periodic_y));
    check_placement(s, periodic_y, r);
    const Totals t = totals(s);
    max_energy = std::max(max_energy, t.kinetic);
    // No disk has more than all the energy; between snapshots the energy stays below twice the
    // largest seen (snapshots are far closer than the time over which the energy changes).
    const double v_bound = std::sqrt(2 * 2 * max_energy);
    double abs_momentum = 0;
    for (size_t i = 0; i < s.vx.size(); ++i) abs_momentum += std::hypot(s.vx[i], s.vy[i]);
    const double energy_scale =
        max_energy + std::abs(balance.gravity_work) + balance.pair_loss + balance.wall_loss;
    const RoundOffBound bound =
        round_off_bound(sim, balance, k, v_bound, 2 * abs_momentum, energy_scale);
    const double dp = std::max(std::abs(t.px - balance.px), std::abs(t.py - balance.py));
    const double de = std::abs(t.kinetic - balance.expected_energy());
    r.worst_momentum_error = std::max(r.worst_momentum_error, dp);
    r.worst_energy_error = std::max(r.worst_energy_error, de);
    r.worst_momentum_ratio = std::max(r.worst_momentum_ratio, dp / bound.momentum);
    r.worst_energy_ratio = std::max(r.worst_energy_ratio, de / bound.energy);
  }
  return r;
}

void expect_clean_trajectory(const TrajectoryReport& r) {
  if (verbose())
    std::printf("min_distance-1 %.3g wall %.3g mom %.3g (ratio %.3g) energy %.3g (ratio %.3g)\n",
                r.min_distance - 1, r.worst_wall_excursion, r.worst_momentum_error,
                r.worst_momentum_ratio, r.worst_energy_error, r.worst_energy_ratio);
  EXPECT_GE(r.min_distance, 1.0 - kContactTolerance) << "two disks overlap in a snapshot";
  EXPECT_LE(r.worst_wall_excursion, kWallTolerance) << "a centre left [0.5, W - 0.5]";
  EXPECT_EQ(r.outside_box, 0) << "a snapshot coordinate is outside the box";
  EXPECT_LE(r.worst_momentum_ratio, 1.0)
      << "total momentum differs from the records by " << r.worst_momentum_error;
  EXPECT_LE(r.worst_energy_ratio, 1.0)
      << "kinetic energy differs from E0 + gravity work - losses by " << r.worst_energy_error;
}

// Everything one checked run needs, wired together.
struct CheckedRun {
  explicit CheckedRun(const EngineConfig& c) : sim(c), records(c), balance(c, initial(sim)) {
    sim.set_observer(&fanout);
  }
  static Snapshot initial(Simulation& s) {
    Snapshot snap;
    s.snapshot(snap);
    return snap;
  }
  TrajectoryReport follow_in_time(double t_end, int snapshots) {
    return follow(sim, balance, snapshots, [&](int k) { sim.advance_to(t_end * k / snapshots); });
  }
  TrajectoryReport follow_in_collisions(double per_particle, int snapshots) {
    const auto chunk = static_cast<std::uint64_t>(per_particle * sim.size() / 2 / snapshots);
    return follow(sim, balance, snapshots, [&](int) { sim.advance_collisions(chunk); });
  }

  Simulation sim;
  RecordChecker records;
  BalanceTracker balance;
  ObserverFanout fanout{&records, &balance};
};

// Periodic box of a triangular crystal with `cols` x `rows` sites at area fraction nu (rows
// even, so that the lattice closes on itself).
EngineConfig crystal_box(int cols, int rows, double nu, double e_n) {
  const double a = std::sqrt(kPi / (2 * std::sqrt(3.0) * nu));  // lattice constant
  EngineConfig c = periodic_box(cols * rows, nu, e_n, 7);
  c.length = cols * a;
  c.width = rows * a * std::sqrt(3.0) / 2;
  return c;
}

// Relative drift of the kinetic energy in an elastic run over 1e3 collisions per particle
// (5e2 N collisions). Two sources: (a) each collision rounds its pair's energy (~2/N of the
// total, at most ~5x that for a fast pair) by a few eps: worst case, with no cancellation,
// 5e2 N * 8 eps * 5 * 2/N ~ 1e-11; (b) the impulse is applied along r_ij / d^2, so a contact
// found at |r_ij| = d (1 + delta) changes the pair's energy by ~4 delta of its normal part: with
// delta ~ 1e-12 (dilute run, see kContactTolerance) and random signs, a walk of 1e5 steps of
// ~4e-12 * 2/N gives ~1e-11 relative (measured: 1e-11 dilute, 1e-13 dense). 1e-10 is above
// both; any wrong impulse (a normalisation error, a missed velocity update) is far larger: a
// relative error of 1e-9 in the impulse fails this and every balance check below.
constexpr double kElasticEnergyDrift = 1e-10;

TEST(Invariants, DenseElasticCrystalKeepsDisksApartAndConserves) {
  // nu = 0.8: above melting (0.70-0.72), disks rattle in their cages with many collisions per
  // unit time, the hardest case for contact detection.
  const EngineConfig c = crystal_box(12, 10, 0.8, 1.0);
  ASSERT_NEAR(area_fraction(c), 0.8, 1e-12);
  CheckedRun run(c);
  const double e0 = run.sim.kinetic_energy();
  const TrajectoryReport r = run.follow_in_collisions(1000, 2000);
  EXPECT_GE(run.sim.collisions_per_particle(), 999.0);
  expect_clean_trajectory(r);
  expect_records_obey_rules(run.records, run.sim);
  EXPECT_EQ(run.records.walls, 0u);
  EXPECT_EQ(run.records.tc_elastic, 0u);
  EXPECT_LE(std::abs(run.sim.kinetic_energy() / e0 - 1), kElasticEnergyDrift);
  EXPECT_EQ(run.balance.pair_loss, 0.0) << "elastic collisions must lose exactly nothing";
}

TEST(Invariants, DiluteElasticGasKeepsDisksApartAndConserves) {
  // nu = 0.05: long flights across many cells, so cell crossings dominate the events.
  const EngineConfig c = periodic_box(200, 0.05, 1.0, 11);
  CheckedRun run(c);
  const double e0 = run.sim.kinetic_energy();
  const TrajectoryReport r = run.follow_in_collisions(1000, 1000);
  expect_clean_trajectory(r);
  expect_records_obey_rules(run.records, run.sim);
  EXPECT_GT(run.sim.counters().cell_crossings, run.sim.counters().pair_collisions);
  EXPECT_LE(std::abs(run.sim.kinetic_energy() / e0 - 1), kElasticEnergyDrift);
}

TEST(Invariants, InelasticCoolingBoxConservesMomentum) {
  // Homogeneous cooling with e_n = 0.9 and TC on: pair collisions conserve momentum exactly,
  // whatever they dissipate; the energy must fall by exactly the recorded losses.
  EngineConfig c = periodic_box(300, 0.3, 0.9, 5);
  c.tc = 1e-5;
  CheckedRun run(c);
  const TrajectoryReport r = run.follow_in_collisions(100, 500);
  expect_clean_trajectory(r);
  expect_records_obey_rules(run.records, run.sim);
  // It did cool: T(tau) ~ exp(-(1 - e^2) tau / 2) ~ 1e-4 after 100 collisions per particle.
  EXPECT_LT(run.sim.kinetic_energy(), 1e-2 * run.balance.initial_energy);
}

// Gravity along x, periodic in y: no walls, so the x-momentum grows exactly as N g t and the
// energy as E0 + g (P_x0 t + N g t^2 / 2) - losses.
void check_free_fall(double e_n) {
  EngineConfig c = periodic_box(400, 0.3, e_n, 3);
  c.gravity = 1;
  c.tc = 1e-5;
  CheckedRun run(c);
  const double px0 = run.balance.px;
  const double t_end = 60;  // vx ~ 60 at the end: long parabolic flights across many cells
  const TrajectoryReport r = run.follow_in_time(t_end, 600);
  expect_clean_trajectory(r);
  expect_records_obey_rules(run.records, run.sim);
  Snapshot s;
  run.sim.snapshot(s);
  const Totals t = totals(s);
  const double n_g_t = c.particles * c.gravity * t_end;
  // Stated directly, not through the tracker: (P_x - P_x0) / (N g t) = 1. The relative
  // round-off is far below 1e-12 (see round_off_bound; the tracker check above is the sharp one).
  EXPECT_NEAR((t.px - px0) / n_g_t, 1.0, 1e-12);
  EXPECT_GT(run.sim.collisions_per_particle(), 10.0);  // the disks did interact
}

TEST(Invariants, FreeFallPeriodicBoxElastic) {
  check_free_fall(1.0);
}
TEST(Invariants, FreeFallPeriodicBoxInelastic) {
  check_free_fall(0.8);
}

// The paper's dense inelastic flow, scaled down: nu = 0.56, e_n = 0.8, beta_w = 0.9, TC on. The
// flow accelerates (U_x ~ 35 at t = 100), so velocities and crossings are large.
EngineConfig dense_inelastic_channel(std::uint64_t seed, bool comoving = true) {
  EngineConfig c = channel(300, 15, 0.56, 0.8, 0.9, seed);
  c.tc = 1e-5;
  c.comoving_frame = comoving;
  return c;
}

void check_dense_inelastic_channel(bool comoving) {
  CheckedRun run(dense_inelastic_channel(2, comoving));
  const TrajectoryReport r = run.follow_in_time(60, 1200);
  expect_clean_trajectory(r);
  expect_records_obey_rules(run.records, run.sim);
  EXPECT_GT(run.records.walls, 1000u);
  EXPECT_GT(run.records.pairs, 50000u);
  EXPECT_GT(run.records.tc_elastic, 0u);  // the TC rule did act, and was checked each time
}

// The engine reports lab-frame values whichever frame it simulates in; check both.
TEST(Invariants, DenseInelasticChannelWithGravityComovingFrame) {
  check_dense_inelastic_channel(true);
}
TEST(Invariants, DenseInelasticChannelWithGravityLabFrame) {
  check_dense_inelastic_channel(false);
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

bool same_bits(const Snapshot& a, const Snapshot& b) {
  return std::memcmp(&a.time, &b.time, sizeof(double)) == 0 && same_bits(a.x, b.x) &&
         same_bits(a.y, b.y) && same_bits(a.vx, b.vx) && same_bits(a.vy, b.vy);
}

// The same sequence of calls on the same configuration and seed.
std::vector<Snapshot> record_run(const EngineConfig& c) {
  Simulation sim(c);
  std::vector<Snapshot> out;
  for (int k = 1; k <= 10; ++k) out.push_back(snapshot_at(sim, 2.0 * k));
  sim.advance_collisions(5000);
  out.emplace_back();
  sim.snapshot(out.back());
  return out;
}

TEST(Invariants, SameSeedIsBitIdenticalOtherSeedDiffers) {
  const std::vector<Snapshot> a = record_run(dense_inelastic_channel(42));
  const std::vector<Snapshot> b = record_run(dense_inelastic_channel(42));
  const std::vector<Snapshot> other = record_run(dense_inelastic_channel(43));
  ASSERT_EQ(a.size(), b.size());
  for (size_t k = 0; k < a.size(); ++k) EXPECT_TRUE(same_bits(a[k], b[k])) << "snapshot " << k;
  EXPECT_FALSE(same_bits(a.front(), other.front()));
  EXPECT_FALSE(same_bits(a.back(), other.back()));
}

}  // namespace
}  // namespace gpf
