// The run's stops: taken at their times in order, never changing the trajectory, with pauses
// between budgets of events however far apart the stops are.
#include "run/run_schedule.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "engine/simulation.hpp"

namespace gpf {
namespace {

EngineConfig small_channel() {
  EngineConfig c;
  c.particles = 200;
  c.width = 12;
  c.length = 3.14159265358979 * 200 / (4 * 0.3 * 12);
  c.e_n = c.e_w = 0.9;
  c.beta_w = 0.5;
  c.seed = 3;
  return c;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

TEST(RunSchedule, StopsComeAtTheirTimesInOrder) {
  Simulation sim(small_channel());
  RunSchedule schedule;
  std::uint64_t a = 0, b = 0;
  std::vector<std::pair<char, double>> seen;
  schedule.add("a", 0, 0.5, 0, a, [&](double t) {
    EXPECT_EQ(sim.time(), t);
    seen.push_back({'a', t});
  });
  schedule.add("b", 1.0, 0.75, 1, b, [&](double t) { seen.push_back({'b', t}); });
  EXPECT_FALSE(schedule.advance(sim, 3.0));
  EXPECT_EQ(sim.time(), 3.0);
  // a at 0, 0.5, ..., 3 (7 stops); b at 1.75, 2.5 (2).
  EXPECT_EQ(a, 7u);
  EXPECT_EQ(b, 2u);
  ASSERT_EQ(seen.size(), 9u);
  for (std::size_t k = 1; k < seen.size(); ++k) EXPECT_LE(seen[k - 1].second, seen[k].second);
  // At a shared time (2.5), the order of adding.
  for (std::size_t k = 1; k < seen.size(); ++k)
    if (seen[k - 1].second == seen[k].second) {
      EXPECT_EQ(seen[k - 1].first, 'a');
    }
  EXPECT_EQ(schedule.next_stop(), 3.25);  // b: 1 + 3 x 0.75
}

// A collision target ends the advance at the event that reaches it, with the stops before it
// taken, and the same state as without any stop.
TEST(RunSchedule, CollisionTargetEndsAtTheSameEventWithOrWithoutStops) {
  Simulation with(small_channel()), without(small_channel());
  RunSchedule stops, none;
  std::uint64_t n = 0;
  Snapshot s;
  stops.add("read", 0, 0.0137, 0, n, [&](double) { with.snapshot(s); });
  const std::uint64_t target = 2 * 200 * 100;
  EXPECT_TRUE(stops.advance(with, RunSchedule::kForever, target));
  EXPECT_TRUE(none.advance(without, RunSchedule::kForever, target));
  EXPECT_GT(n, 100u);
  EXPECT_EQ(with.time(), without.time());
  EXPECT_EQ(with.counters().pair_collisions, without.counters().pair_collisions);
  Snapshot a, b;
  with.snapshot(a);
  without.snapshot(b);
  EXPECT_TRUE(same_bits(a.x, b.x) && same_bits(a.vy, b.vy));
}

// However far apart the stops are, the run pauses (stall watch, signals, checkpoints) after
// every budget of events: a signal is honoured within one budget in every phase.
TEST(RunSchedule, PausesBetweenBudgetsWhateverTheStops) {
  Simulation sim(small_channel());
  RunSchedule schedule;
  std::uint64_t n = 0;
  schedule.add("far", 1e9, 1e9, 0, n, [](double) {});
  std::uint64_t pauses = 0, events_at_last = 0, longest = 0;
  const auto events = [&] {
    const Counters& c = sim.counters();
    return c.collisions() + c.cell_crossings + c.stale_events;
  };
  const std::uint64_t target = 2 * 200 * 30000;
  EXPECT_TRUE(schedule.advance(sim, RunSchedule::kForever, target, [&] {
    ++pauses;
    longest = std::max(longest, events() - events_at_last);
    events_at_last = events();
  }));
  EXPECT_EQ(n, 0u);
  EXPECT_GE(pauses, events() / RunSchedule::kBudget - 1);
  // A budget counts handled events; re-centring the frame adds none.
  EXPECT_LE(longest, RunSchedule::kBudget);
}

TEST(RunSchedule, RefusesAStopThatNeverComesOrCannotRepeat) {
  RunSchedule schedule;
  std::uint64_t n = 0;
  EXPECT_THROW(schedule.add("zero", 0, 0, 0, n, [](double) {}), std::invalid_argument);
  EXPECT_THROW(schedule.add("inf", RunSchedule::kForever, 1, 0, n, [](double) {}),
               std::invalid_argument);
}

}  // namespace
}  // namespace gpf
