// A simulation saved and restored continues bit for bit as the one never stopped.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <sstream>

#include "engine/simulation.hpp"

using namespace gpf;

namespace {

EngineConfig paper_like_channel() {
  EngineConfig c;
  c.particles = 300;
  c.width = 15;
  c.length = M_PI * c.particles / (4 * 0.5 * c.width);
  c.e_n = c.e_w = 0.8;
  c.beta_w = 0.5;
  c.gravity = 1;
  return c;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

}  // namespace

TEST(Checkpoint, RestoredRunContinuesBitIdentically) {
  Simulation original(paper_like_channel());
  original.advance_collisions(50000);  // the frame has moved, queue retuned, TC active
  original.advance_to(original.time() + 0.37);
  std::stringstream state;
  original.save(state);
  Simulation restored = Simulation::load(state);
  for (int k = 0; k < 5; ++k) {
    original.advance_collisions(20000);
    restored.advance_collisions(20000);
    original.advance_to(original.time() + 0.1);
    restored.advance_to(restored.time() + 0.1);
  }
  Snapshot a, b;
  original.snapshot(a);
  restored.snapshot(b);
  EXPECT_EQ(a.time, b.time);
  EXPECT_TRUE(same_bits(a.x, b.x) && same_bits(a.y, b.y));
  EXPECT_TRUE(same_bits(a.vx, b.vx) && same_bits(a.vy, b.vy));
  EXPECT_EQ(original.counters().collisions(), restored.counters().collisions());
  EXPECT_EQ(original.counters().tc_elastic, restored.counters().tc_elastic);
}

// A state whose disk records disagree with the cells (or name a partner that is no disk) is
// refused at load rather than trusted by the event loop. The layout written by save: tag, three
// 32-bit sizes, the config, lo, hi, time, then the disk records (a count, then 64 bytes each,
// whose slot sits at byte 52) and the pending events (a count, then 32 bytes each, whose
// partner sits at byte 16).
TEST(Checkpoint, DisksThatDisagreeWithTheirCellsAreRefused) {
  Simulation sim(paper_like_channel());
  sim.advance_collisions(3000);
  std::stringstream state;
  sim.save(state);
  const std::string bytes = state.str();
  const std::size_t disks_at = 8 + 3 * 4 + sizeof(EngineConfig) + 3 * sizeof(double) + 8;
  const std::size_t pending_at = disks_at + sim.size() * 64 + 8;
  const std::size_t slot_at = disks_at + 7 * 64 + 52, partner_at = pending_at + 5 * 32 + 16;
  auto read = [&](std::size_t at) {
    std::int32_t v;
    std::memcpy(&v, bytes.data() + at, sizeof v);
    return v;
  };
  // The offsets land on a slot and a partner (values in their ranges).
  ASSERT_GE(read(slot_at), 0);
  ASSERT_LT(read(slot_at), sim.cells().capacity());
  ASSERT_GE(read(partner_at), -3);
  ASSERT_LT(read(partner_at), sim.size());
  auto load_with = [&](std::size_t at, std::int32_t value) {
    std::string changed = bytes;
    std::memcpy(changed.data() + at, &value, sizeof value);
    std::stringstream in(changed);
    return Simulation::load(in);
  };
  EXPECT_NO_THROW(load_with(slot_at, read(slot_at)));
  EXPECT_THROW(load_with(slot_at, read(slot_at) + 1), std::runtime_error);  // another member
  EXPECT_THROW(load_with(slot_at, 99), std::runtime_error);
  EXPECT_THROW(load_with(slot_at, -1), std::runtime_error);
  EXPECT_THROW(load_with(partner_at, sim.size()), std::runtime_error);
  EXPECT_THROW(load_with(partner_at, -4), std::runtime_error);
}

TEST(Checkpoint, TruncatedOrForeignStateIsRefused) {
  Simulation sim(paper_like_channel());
  std::stringstream state;
  sim.save(state);
  const std::string bytes = state.str();
  std::stringstream truncated(bytes.substr(0, bytes.size() / 2));
  EXPECT_THROW(Simulation::load(truncated), std::runtime_error);
  std::stringstream foreign("this is not a gpf checkpoint at all, just some text");
  EXPECT_THROW(Simulation::load(foreign), std::runtime_error);
}
