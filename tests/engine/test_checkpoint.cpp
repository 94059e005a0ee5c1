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
