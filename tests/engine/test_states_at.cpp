// Disk states at a time without syncing: advance_events_to + states_at leave the trajectory bit
// for bit as it was, and give the states advance_to + snapshot would.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "engine/simulation.hpp"
#include "physics_support.hpp"

namespace gpf {
namespace {

using namespace physics_test;

// Gravity-driven, so the mean flow grows and the comoving frame moves: states_at must add both
// the free-fall term and the frame offset.
EngineConfig walled_channel() {
  return channel(200, 12, 0.3, 0.8, 0.5, 3);
}
// Elastic: inelastic disks without walls would cool until they hardly collide.
EngineConfig periodic_channel() {
  EngineConfig c = channel(200, 12, 0.3, 1.0, 1, 5);
  c.boundary_y = BoundaryY::periodic;
  return c;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

Simulation clone(const Simulation& sim) {
  std::stringstream state;
  sim.save(state);
  return Simulation::load(state);
}

// states (storage order of sim) against a snapshot (id order) of a run with the same storage
// order; x compared as a periodic coordinate, so that 0 and L - tiny agree. Returns the largest
// difference of any component.
double max_difference(const Simulation& sim, const std::vector<DiskState>& states,
                      const Snapshot& s) {
  const double L = sim.config().length, W = sim.config().width;
  const bool periodic_y = sim.config().boundary_y == BoundaryY::periodic;
  double worst = 0;
  for (int id = 0; id < sim.size(); ++id) {
    const DiskState& d = states.at(sim.storage_index(id));
    EXPECT_TRUE(d.x >= 0 && d.x < L) << "disk " << id << " x = " << d.x;
    if (periodic_y) {
      EXPECT_TRUE(d.y >= 0 && d.y < W) << "disk " << id << " y = " << d.y;
    }
    const double dy = periodic_y ? min_image(d.y - s.y[id], W) : d.y - s.y[id];
    for (const double diff : {min_image(d.x - s.x[id], L), dy, d.vx - s.vx[id], d.vy - s.vy[id]})
      worst = std::max(worst, std::fabs(diff));
  }
  return worst;
}

// Sampling times that do not line up with anything in the run.
double probe_step(int k) {
  return 0.0371 + 0.0213 * (k % 7);
}

class StatesAt : public ::testing::TestWithParam<bool> {
 protected:
  EngineConfig config() const { return GetParam() ? periodic_channel() : walled_channel(); }
};

TEST_P(StatesAt, ProbingLeavesTheTrajectoryBitIdentical) {
  const EngineConfig c = config();
  Simulation plain(c), probed(c);
  std::vector<DiskState> states;
  Snapshot a, b;
  constexpr double kSyncEvery = 0.5;  // as a statistics sampler would
  int probes = 0, compared = 0;
  for (int k = 1; plain.collisions_per_particle() < 300; ++k) {
    const double t_sync = k * kSyncEvery;
    for (double t = probed.time() + probe_step(probes); t < t_sync; t += probe_step(++probes)) {
      probed.advance_events_to(t);
      EXPECT_EQ(probed.time(), t);
      probed.states_at(t, states);
    }
    // A probe exactly at the sync time gives the synced run's states.
    probed.advance_events_to(t_sync);
    probed.states_at(t_sync, states);
    plain.advance_to(t_sync);
    plain.snapshot(a);
    if (k % 10 == 0) {
      ASSERT_LT(max_difference(probed, states, a), 1e-12) << "t = " << t_sync;
      ++compared;
    }
    probed.advance_to(t_sync);
  }
  ASSERT_GT(compared, 5);
  EXPECT_NE(plain.frame_velocity(), 0.0);  // the frame offset was exercised
  probed.snapshot(b);
  EXPECT_EQ(a.time, b.time);
  EXPECT_TRUE(same_bits(a.x, b.x) && same_bits(a.y, b.y));
  EXPECT_TRUE(same_bits(a.vx, b.vx) && same_bits(a.vy, b.vy));
  EXPECT_EQ(plain.frame_velocity(), probed.frame_velocity());
  const Counters &p = plain.counters(), &q = probed.counters();
  EXPECT_EQ(p.pair_collisions, q.pair_collisions);
  EXPECT_EQ(p.wall_collisions, q.wall_collisions);
  EXPECT_EQ(p.tc_elastic, q.tc_elastic);
  EXPECT_EQ(p.cell_crossings, q.cell_crossings);
  EXPECT_EQ(p.stale_events, q.stale_events);
  // And collision-driven advancing after a probe continues alike too.
  const std::uint64_t before = probed.counters().collisions();
  probed.advance_events_to(probed.time() + 0.0123);
  const std::uint64_t probed_collisions = probed.counters().collisions() - before;
  ASSERT_LT(probed_collisions, 5000u);
  plain.advance_collisions(5000);
  probed.advance_collisions(5000 - probed_collisions);
  plain.snapshot(a);
  probed.snapshot(b);
  EXPECT_EQ(a.time, b.time);
  EXPECT_TRUE(same_bits(a.x, b.x) && same_bits(a.vx, b.vx));
}

TEST_P(StatesAt, MatchesTheSnapshotOfASyncedCopy) {
  Simulation sim(config());
  sim.advance_to(30);  // flowing, the frame re-centred
  ASSERT_NE(sim.frame_velocity(), 0.0);
  std::vector<DiskState> states;
  Snapshot s;
  double worst = 0;
  for (int k = 0; k < 60; ++k) {
    Simulation copy = clone(sim);  // unsynced clocks and all
    const double t = sim.time() + 3 * probe_step(k);
    sim.advance_events_to(t);
    sim.states_at(t, states);
    copy.advance_to(t);
    copy.snapshot(s);
    worst = std::max(worst, max_difference(copy, states, s));
  }
  EXPECT_LT(worst, 1e-12);
}

INSTANTIATE_TEST_SUITE_P(Channels, StatesAt, ::testing::Values(false, true),
                         [](const auto& info) { return info.param ? "PeriodicY" : "Walls"; });

TEST(StatesAtPreconditions, RefusesTimesItCannotAnswer) {
  Simulation sim(walled_channel());
  sim.advance_collisions(2000);
  std::vector<DiskState> states;
  const double now = sim.time();
  EXPECT_THROW(sim.states_at(now - 0.1, states), std::invalid_argument);
  EXPECT_THROW(sim.advance_events_to(now - 0.1), std::invalid_argument);
  EXPECT_THROW(sim.states_at(now + 100, states), std::logic_error);  // events are due before
  sim.states_at(now, states);
  EXPECT_EQ(states.size(), std::size_t(sim.size()));
}

// The lab x of snapshots and collision records reduces a sum that grows with the frame's offset;
// fast_fmod must give std::fmod's bits wherever the sum may land, near multiples above all.
TEST(FastFmod, SameBitsAsFmod) {
  const auto same = [](double v, double m) {
    const double a = fast_fmod(v, m), b = std::fmod(v, m);
    return std::memcmp(&a, &b, sizeof a) == 0 || (std::isnan(a) && std::isnan(b));
  };
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(0, 1);
  int bad = 0, cases = 0;
  for (double m : {1.0, 0.1, 40.707, 760.27, 1519.6, 3.0e-3, 1.0 / 3}) {
    for (double v : {0.0, -0.0, 1e-300, m, -m, 0.5 * m, 0x1p52 * m, 0x1p53 * m, 1e300,
                     std::numeric_limits<double>::infinity(), std::nan("")}) {
      bad += !same(v, m), ++cases;
    }
    for (int k = 0; k < 20000; ++k) {
      // Multiples of m as they round, one ulp either side, and values anywhere up to 1e7 m.
      const double n = std::floor(std::ldexp(unit(rng), int(unit(rng) * 40)));
      const double near = n * m;
      for (double v : {near, std::nextafter(near, 0.0), std::nextafter(near, 1e308),
                       unit(rng) * 1e7 * m, unit(rng) * m})
        bad += !same(v, m), ++cases;
    }
  }
  EXPECT_EQ(bad, 0) << "of " << cases;
}

// The run protocol advances in budgets of events and looks at the next event's time in between
// (run/stall_watch.hpp): the same events in the same order as advance_to, so the same bits.
TEST(AdvanceEventsWithin, BudgetsOfEventsGiveTheBitsOfAdvanceTo) {
  for (const EngineConfig& config : {walled_channel(), periodic_channel()}) {
    Simulation whole(config), budgets(config);
    Snapshot a, b;
    for (int step = 1; step <= 40; ++step) {
      const double t = 0.25 * step;
      whole.advance_to(t);
      int calls = 0;
      while (!budgets.advance_events_within(t, 7)) {
        ++calls;
        EXPECT_LE(budgets.next_event_time(), t);
        EXPECT_LT(budgets.time(), t);
      }
      EXPECT_EQ(budgets.time(), t);
      EXPECT_GT(budgets.next_event_time(), t);
      budgets.advance_to(t);
      EXPECT_GT(calls, 0);
      whole.snapshot(a);
      budgets.snapshot(b);
      ASSERT_TRUE(same_bits(a.x, b.x) && same_bits(a.y, b.y) && same_bits(a.vx, b.vx) &&
                  same_bits(a.vy, b.vy))
          << "t = " << t;
      ASSERT_EQ(whole.counters().collisions(), budgets.counters().collisions());
    }
  }
}

}  // namespace
}  // namespace gpf
