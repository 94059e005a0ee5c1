// sort_storage renumbers the engine's storage in cell order. Users must not be able to tell:
// the same collision records (ids, times, impulses), snapshots and counters, to the bit, as a
// run that never sorts. Bit identity (not a tolerance) is expected because the sort keeps every
// cell's members in their slot order, so each scan meets the same candidates in the same order
// and computes the same pair times with the same operations, and the sums over disks (mean flow,
// kinetic energy) run in id order. The one thing that could differ is the order in which the
// queue hands out two events with exactly the same time; the runs below would show it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <vector>

#include "engine/simulation.hpp"
#include "physics_support.hpp"

using namespace gpf;

namespace {

class Recorder : public CollisionObserver {
 public:
  void on_collision(const CollisionRecord& c) override { records.push_back(c); }
  std::vector<CollisionRecord> records;
};

bool same(double a, double b) {
  return std::memcmp(&a, &b, sizeof(double)) == 0;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

// Index of the first record that differs, or -1.
long first_difference(const std::vector<CollisionRecord>& a,
                      const std::vector<CollisionRecord>& b) {
  for (size_t k = 0; k < std::min(a.size(), b.size()); ++k) {
    const CollisionRecord &p = a[k], &q = b[k];
    if (p.kind != q.kind || p.i != q.i || p.j != q.j || !same(p.time, q.time) || !same(p.x, q.x) ||
        !same(p.y, q.y) || !same(p.dx, q.dx) || !same(p.dy, q.dy) || !same(p.dpx, q.dpx) ||
        !same(p.dpy, q.dpy) || !same(p.energy_loss, q.energy_loss) || p.tc_elastic != q.tc_elastic)
      return static_cast<long>(k);
  }
  return a.size() == b.size() ? -1 : static_cast<long>(std::min(a.size(), b.size()));
}

void expect_same_snapshots(const Simulation& a, const Simulation& b) {
  Snapshot p, q;
  a.snapshot(p);
  b.snapshot(q);
  EXPECT_TRUE(same(p.time, q.time));
  EXPECT_TRUE(same_bits(p.x, q.x) && same_bits(p.y, q.y));
  EXPECT_TRUE(same_bits(p.vx, q.vx) && same_bits(p.vy, q.vy));
  EXPECT_TRUE(same(a.kinetic_energy(), b.kinetic_energy()));
}

// Disks whose storage index differs from their id: > 0 once the sort did something.
int moved(const Simulation& s) {
  int n = 0;
  for (int id = 0; id < s.size(); ++id) n += s.storage_index(id) != id;
  return n;
}

EngineConfig channel() {  // walls, gravity, inelastic with TC, moving frame
  EngineConfig c;
  c.particles = 400;
  c.width = 15;
  c.length = M_PI * c.particles / (4 * 0.4 * c.width);
  c.e_n = c.e_w = 0.9;
  c.beta_w = 0.5;
  c.gravity = 1;
  c.sort_storage = false;  // only the explicit sorts below
  return c;
}

// Periodic both ways (image shifts in every scan), elastic.
EngineConfig box(int n, double nu) {
  return physics_test::periodic_box(n, nu, 1.0, 1);
}

void check_explicit_sorts_are_invisible(const EngineConfig& config) {
  Simulation sorted(config), plain(config);
  Recorder rs, rp;
  sorted.set_observer(&rs);
  plain.set_observer(&rp);
  int max_moved = 0;
  for (int round = 0; round < 8; ++round) {
    sorted.sort_storage();
    max_moved = std::max(max_moved, moved(sorted));
    sorted.advance_collisions(15000);
    plain.advance_collisions(15000);
    sorted.advance_to(sorted.time() + 0.05);  // a sort between events of different clocks
    plain.advance_to(plain.time() + 0.05);
  }
  EXPECT_GT(max_moved, config.particles / 10);  // the storage order really changed
  EXPECT_EQ(sorted.counters().storage_sorts, 8u);
  ASSERT_EQ(rs.records.size(), rp.records.size());
  EXPECT_EQ(first_difference(rs.records, rp.records), -1);
  EXPECT_EQ(sorted.counters().collisions(), plain.counters().collisions());
  EXPECT_EQ(sorted.counters().cell_crossings, plain.counters().cell_crossings);
  EXPECT_EQ(sorted.counters().stale_events, plain.counters().stale_events);
  expect_same_snapshots(sorted, plain);
}

}  // namespace

TEST(StorageSort, InvisibleInAChannel) {
  check_explicit_sorts_are_invisible(channel());
}

TEST(StorageSort, InvisibleInAPeriodicBox) {
  EngineConfig c = box(500, 0.5);
  c.sort_storage = false;
  check_explicit_sorts_are_invisible(c);
}

// A large dilute box crosses cells quickly, so the engine sorts on its own; the twin with
// sorting switched off must agree to the bit. Large enough that both also prefetch each bucket
// of events (prefetch_bucket), which reads the storage being renumbered.
TEST(StorageSort, AutomaticSortInALargeSystemIsInvisible) {
  EngineConfig c =
      box(std::max(Simulation::kSortMinParticles, Simulation::kPrefetchMinParticles), 0.1);
  EngineConfig off = c;
  off.sort_storage = false;
  Simulation automatic(c), plain(off);
  Recorder ra, rp;
  automatic.set_observer(&ra);
  plain.set_observer(&rp);
  for (int k = 0; k < 6 && automatic.counters().storage_sorts < 2; ++k) {
    automatic.advance_collisions(2 * std::uint64_t(c.particles));
    plain.advance_collisions(2 * std::uint64_t(c.particles));
  }
  EXPECT_GE(automatic.counters().storage_sorts, 2u);
  EXPECT_EQ(plain.counters().storage_sorts, 0u);
  EXPECT_GT(moved(automatic), c.particles / 10);
  EXPECT_EQ(first_difference(ra.records, rp.records), -1);
  expect_same_snapshots(automatic, plain);
}

// The storage order is part of the saved state: a sorted run restored from a checkpoint goes on
// exactly like the original, and its snapshots still come in id order.
TEST(StorageSort, CheckpointKeepsTheOrder) {
  const EngineConfig c = channel();
  Simulation original(c), plain(c);
  original.advance_collisions(20000);
  plain.advance_collisions(20000);
  original.sort_storage();
  std::stringstream state;
  original.save(state);
  Simulation restored = Simulation::load(state);
  EXPECT_EQ(moved(restored), moved(original));
  for (Simulation* s : {&original, &restored, &plain}) s->advance_collisions(20000);
  expect_same_snapshots(original, restored);
  expect_same_snapshots(original, plain);
}
