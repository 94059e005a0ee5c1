// build/wave_field_bench [particles]: the cost of sampling nu(x, t) and j(x, t) (WaveField) and
// of the disk states it reads (Simulation::states_at), beside the engine's own cost per unit
// time, in a channel after the paper's (W = 31, nu = 0.3). Times are this thread's CPU time,
// fastest of several rounds, so that other work on a shared machine counts as little as it
// can. Prints figures, asserts nothing.
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <vector>

#include "engine/simulation.hpp"
#include "stats/wave_field.hpp"

namespace {

double cpu_seconds() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

// Fastest of several rounds, in ns per call.
template <class F>
double fastest_ns(int calls, F&& f) {
  double best = 1e300;
  for (int round = 0; round < 9; ++round) {
    const double start = cpu_seconds();
    for (int k = 0; k < calls; ++k) f();
    best = std::min(best, (cpu_seconds() - start) * 1e9 / calls);
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace gpf;
  const int particles = argc > 1 ? std::max(10, std::atoi(argv[1])) : 6000;
  EngineConfig e;
  e.particles = particles;
  e.width = 31;
  e.length = particles * std::numbers::pi / (4 * 0.3 * e.width);
  e.e_n = e.e_w = 0.8;
  e.beta_w = 0.5;
  Simulation sim(e);
  sim.advance_to(50);  // flowing, the frame moving

  // The engine's cost per unit of simulated time, for scale.
  const std::uint64_t c0 = sim.counters().collisions();
  const double t0 = sim.time(), start = cpu_seconds();
  constexpr double kSpan = 20;
  sim.advance_to(t0 + kSpan);
  const double engine_ns = (cpu_seconds() - start) * 1e9;
  const double collisions = double(sim.counters().collisions() - c0);
  const double engine_ns_per_time = engine_ns / kSpan;
  std::printf(
      "N = %d, L = %.1f, W = %.0f: engine %.0f ns per collision, %.3g collisions and "
      "%.1f ms per unit time\n",
      particles, e.length, e.width, engine_ns / collisions, collisions / kSpan,
      engine_ns_per_time * 1e-6);

  std::vector<DiskState> states;
  const double t = sim.time();
  const double states_ns = fastest_ns(300, [&] { sim.states_at(t, states); });
  std::printf("states_at: %.2f ns per disk\n", states_ns / particles);

  struct Case {
    double column_width;
    std::vector<std::pair<int, int>> bands;
  };
  const std::vector<std::pair<int, int>> three = {{1, 3}, {8, 11}, {16, 18}};
  const std::vector<Case> cases = {{1, {}},   {2.5, {}},  {0.7, {}},
                                   {0.3, {}}, {1, three}, {2.5, three}};
  for (const Case& c : cases) {
    WaveFieldConfig w;
    w.length = e.length;
    w.width = e.width;
    w.settings.column_width = c.column_width;
    for (const auto& [lo, hi] : c.bands) w.settings.bands.push_back({lo, hi});
    w.frame_velocity = sim.frame_velocity();
    w.settings.max_megabytes = 64;
    WaveField field(w);
    double when = t;  // rows must come in time order
    const double ns = fastest_ns(300, [&] { field.sample(when += 0.1, states); });
    const int bands = field.bands();
    const double per_disk = ns / particles;
    // The sampling interval at which states_at and the field together cost 5 % of the engine.
    const double every = (ns + states_ns) / (0.05 * engine_ns_per_time);
    std::printf(
        "column %.1f (dx %.4f), %d band%s: %5.2f ns per disk per band (%5.2f per disk); "
        "5 %% of the engine at every = %.3f\n",
        c.column_width, field.dx(), bands, bands > 1 ? "s" : " ", per_disk / bands, per_disk,
        every);
  }
  return 0;
}
