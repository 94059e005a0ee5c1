// Reading the engine never changes it: stops at any times, states_at, snapshots and images leave
// the trajectory bit for bit as that of a run that never stopped.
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

bool same_state(const Simulation& a, const Simulation& b) {
  Snapshot x, y;
  a.snapshot(x);
  b.snapshot(y);
  const Counters &p = a.counters(), &q = b.counters();
  return x.time == y.time && same_bits(x.x, y.x) && same_bits(x.y, y.y) && same_bits(x.vx, y.vx) &&
         same_bits(x.vy, y.vy) && a.frame_velocity() == b.frame_velocity() &&
         p.pair_collisions == q.pair_collisions && p.wall_collisions == q.wall_collisions &&
         p.tc_elastic == q.tc_elastic && p.cell_crossings == q.cell_crossings &&
         p.stale_events == q.stale_events;
}

// Every read the run protocol makes (snapshot, states_at, kinetic energy, images) at stops that
// line up with nothing, against one run that never stops: the same events, the same bits.
TEST_P(StatesAt, StoppingAndReadingNeverChangeTheTrajectory) {
  const EngineConfig c = config();
  Simulation plain(c), probed(c);
  std::vector<DiskState> states;
  std::vector<std::int32_t> ix, iy;
  Snapshot s;
  double t = 0;
  int probes = 0;
  while (probed.collisions_per_particle() < 300) {
    t += probe_step(probes++);
    probed.advance_to(t);
    EXPECT_EQ(probed.time(), t);
    probed.states_at(t, states);
    probed.snapshot(s);
    probed.images(ix, iy);
    EXPECT_GT(probed.kinetic_energy(), 0);
  }
  plain.advance_to(t);
  EXPECT_NE(plain.frame_velocity(), 0.0);  // the frame re-centred on the way
  EXPECT_TRUE(same_state(plain, probed));
  // And collision-driven advancing after a probe continues alike too.
  const std::uint64_t before = probed.counters().collisions();
  probed.advance_to(probed.time() + 0.0123);
  const std::uint64_t probed_collisions = probed.counters().collisions() - before;
  ASSERT_LT(probed_collisions, 5000u);
  plain.advance_collisions(5000);
  probed.advance_collisions(5000 - probed_collisions);
  EXPECT_TRUE(same_state(plain, probed));
}

// A stop at a collision target ends at the event that reaches it, wherever the time stops fall.
TEST_P(StatesAt, CollisionTargetsStopAtTheSameEvent) {
  const EngineConfig c = config();
  Simulation coarse(c), fine(c);
  const std::uint64_t target = 2 * 200 * 150;  // 150 collisions per particle
  ASSERT_EQ(coarse.advance_within(1e9, UINT64_MAX, target), Simulation::Advance::collisions);
  for (int k = 1;; ++k) {
    const Simulation::Advance a = fine.advance_within(0.05 * k, 13, target);
    if (a == Simulation::Advance::collisions) break;
    ASSERT_LT(fine.time(), coarse.time() + 1);
  }
  EXPECT_GE(coarse.collision_units_done(), target);
  EXPECT_LE(coarse.collision_units_done(), target + 1);  // a pair adds 2 units at once
  EXPECT_TRUE(same_state(coarse, fine));
}

// The images count every crossing of the periodic edges: unwrapped positions read rarely (the
// disks cross the box many times in between) equal those followed by small steps.
TEST_P(StatesAt, ImagesUnwrapAnyNumberOfCrossings) {
  const EngineConfig c = config();
  const double L = c.length, W = c.width;
  const bool periodic_y = c.boundary_y == BoundaryY::periodic;
  Simulation sim(c);
  sim.advance_to(20);  // flowing
  Snapshot s;
  std::vector<std::int32_t> ix, iy;
  sim.snapshot(s);
  sim.images(ix, iy);
  const std::vector<std::int32_t> start_ix = ix, start_iy = iy;
  const int n = sim.size();
  // Unwrapped positions followed in steps short enough that no disk moves half a box, by
  // minimum-image increments of the wrapped ones.
  std::vector<double> followed_x(n), followed_y(n), last_x = s.x, last_y = s.y, start_x(n);
  for (int i = 0; i < n; ++i) {
    followed_x[i] = start_x[i] = s.x[i] + ix[i] * L;
    followed_y[i] = s.y[i] + iy[i] * W;
  }
  for (int k = 1; k <= 1500; ++k) {
    sim.advance_to(20 + k * 0.02);
    sim.snapshot(s);
    for (int i = 0; i < n; ++i) {
      followed_x[i] += min_image(s.x[i] - last_x[i], L);
      followed_y[i] += periodic_y ? min_image(s.y[i] - last_y[i], W) : s.y[i] - last_y[i];
    }
    last_x = s.x, last_y = s.y;
  }
  sim.images(ix, iy);
  double worst = 0, travelled = 0;
  int crossed = 0;
  for (int i = 0; i < n; ++i) {
    crossed += ix[i] != start_ix[i] || iy[i] != start_iy[i];
    worst = std::max(worst, std::fabs(s.x[i] + ix[i] * L - followed_x[i]));
    worst = std::max(worst, std::fabs(s.y[i] + iy[i] * W - followed_y[i]));
    if (!periodic_y) {
      EXPECT_EQ(iy[i], 0);
    }
    travelled = std::max(travelled, std::fabs(followed_x[i] - start_x[i]));
  }
  // The test saw crossings: many per disk in the gravity-driven flow, some in the elastic gas.
  if (periodic_y) {
    EXPECT_GT(crossed, n / 10);
  } else {
    EXPECT_GT(travelled, 3 * L);
  }
  // Round-off of sums of a few thousand increments of O(1): far below a box.
  EXPECT_LT(worst, 1e-6 * L);
}

TEST_P(StatesAt, StatesAtNowAreTheSnapshot) {
  Simulation sim(config());
  sim.advance_to(30);
  std::vector<DiskState> states;
  Snapshot s;
  for (int k = 0; k < 20; ++k) {
    const double t = sim.time() + 3 * probe_step(k);
    sim.advance_to(t);
    sim.states_at(t, states);
    sim.snapshot(s);
    ASSERT_EQ(max_difference(sim, states, s), 0.0);
  }
}

INSTANTIATE_TEST_SUITE_P(Channels, StatesAt, ::testing::Values(false, true),
                         [](const auto& info) { return info.param ? "PeriodicY" : "Walls"; });

TEST(StatesAtPreconditions, RefusesTimesItCannotAnswer) {
  Simulation sim(walled_channel());
  sim.advance_collisions(2000);
  std::vector<DiskState> states;
  const double now = sim.time();
  EXPECT_THROW(sim.states_at(now - 0.1, states), std::invalid_argument);
  EXPECT_THROW(sim.advance_to(now - 0.1), std::invalid_argument);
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
TEST(AdvanceWithin, BudgetsOfEventsGiveTheBitsOfAdvanceTo) {
  for (const EngineConfig& config : {walled_channel(), periodic_channel()}) {
    Simulation whole(config), budgets(config);
    for (int step = 1; step <= 40; ++step) {
      const double t = 0.25 * step;
      whole.advance_to(t);
      int calls = 0;
      while (budgets.advance_within(t, 7) == Simulation::Advance::budget) {
        ++calls;
        EXPECT_LE(budgets.next_event_time(), t);
        EXPECT_LT(budgets.time(), t);
      }
      EXPECT_EQ(budgets.time(), t);
      EXPECT_GT(budgets.next_event_time(), t);
      EXPECT_GT(calls, 0);
      ASSERT_TRUE(same_state(whole, budgets)) << "t = " << t;
    }
  }
}

}  // namespace
}  // namespace gpf
