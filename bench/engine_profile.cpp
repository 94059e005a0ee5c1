// Fixed-work engine run for instruction and cache-miss counts (valgrind --tool=cachegrind):
// the bench cases of `gpf bench`, warmed up, then a fixed number of collisions. Run twice with
// different counts and subtract to get the cost per collision without the warmup.
// Usage: engine_profile box|channel N NU WARMUP_PER_PARTICLE COLLISIONS
// Not a CMake target (built by hand against the engine sources, with -g for cg_annotate, and
// the flags CMake gives the engine):
//   g++ -O3 -g -std=c++20 -DNDEBUG -Isrc -fno-math-errno -ffp-contract=off -fno-trapping-math \
//       -c src/engine/pair_batch.cpp -o /tmp/pair_batch.o
//   g++ -O3 -g -std=c++20 -DNDEBUG -Isrc -fno-math-errno -ffp-contract=off \
//       bench/engine_profile.cpp $(ls src/engine/*.cpp | grep -v pair_batch) /tmp/pair_batch.o -o
//       ep
// Cachegrind takes its LL size from the host, which here reports 512 MB: give a real one,
// e.g. --D1=49152,12,64 --LL=33554432,16,64 (48 kB L1, 32 MB L3), or LL misses read zero.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "engine/simulation.hpp"

int main(int argc, char** argv) {
  if (argc != 6) {
    std::fprintf(stderr, "usage: engine_profile box|channel N NU WARMUP COLLISIONS\n");
    return 2;
  }
  const std::string kind = argv[1];
  gpf::EngineConfig c;
  c.particles = std::atoi(argv[2]);
  const double nu = std::atof(argv[3]);
  if (kind == "box") {
    c.boundary_y = gpf::BoundaryY::periodic;
    c.gravity = 0;
    c.e_n = c.e_w = c.beta_w = 1;
    c.width = c.length = std::sqrt(M_PI * c.particles / (4 * nu));
  } else {
    c.width = 31;
    c.length = M_PI * c.particles / (4 * nu * c.width);
    c.e_n = c.e_w = nu > 0.1 ? 0.8 : 0.99;
    c.beta_w = nu > 0.1 ? 0.9 : 0.1;
    c.gravity = 1;
    c.tc = 1e-5;
  }
  gpf::Simulation sim(c);
  sim.advance_collisions(static_cast<std::uint64_t>(std::atof(argv[4]) * c.particles));
  const gpf::Counters start = sim.counters();
  const auto t0 = std::chrono::steady_clock::now();
  sim.advance_collisions(std::strtoull(argv[5], nullptr, 10));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const gpf::Counters& end = sim.counters();
  const double n = static_cast<double>(end.collisions() - start.collisions());
  std::printf("collisions %.0f ns/coll %.0f crossings/coll %.3f stale/coll %.3f E %.17g\n", n,
              n > 0 ? 1e9 * seconds / n : 0.0, (end.cell_crossings - start.cell_crossings) / n,
              (end.stale_events - start.stale_events) / n, sim.kinetic_energy());
  return 0;
}
