// Fixed-work run of gpf run's sampling phase for instruction counts (valgrind --tool=callgrind):
// a channel warmed up, then a fixed number of sample intervals (2.5 collisions per particle
// each), bare or with what gpf run adds (snapshot, ChannelStatistics, RunSummary, the collision
// observer, and with `waves` the wave field on its own clock), as `gpf bench --only sampling`
// times it. The two modes follow the same trajectory, so their difference is the sampling's cost.
// Usage: sampling_profile paper|wave WARMUP_PER_PARTICLE SAMPLES bare|stats|waves
// Not a CMake target; built by hand against the built libraries, e.g.
//   g++ -O2 -g -std=c++20 -DNDEBUG -Isrc bench/sampling_profile.cpp build/libgpf_stats.a \
//       build/libgpf_engine.a -o /tmp/sampling_profile
//   valgrind --tool=callgrind --callgrind-out-file=cg.out \
//       --toggle-collect='Sampler::run(*)' /tmp/sampling_profile paper 2000 400 stats
// (--toggle-collect leaves the warm-up out; callgrind_annotate --inclusive=yes splits the rest.)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

#include "engine/simulation.hpp"
#include "stats/channel_statistics.hpp"
#include "stats/run_summary.hpp"
#include "stats/wave_field.hpp"

namespace {

class FanOut : public gpf::CollisionObserver {
 public:
  FanOut(gpf::CollisionObserver& a, gpf::CollisionObserver& b) : a_(a), b_(b) {}
  void on_collision(const gpf::CollisionRecord& c) override {
    a_.on_collision(c);
    b_.on_collision(c);
  }

 private:
  gpf::CollisionObserver& a_;
  gpf::CollisionObserver& b_;
};

struct Sampler {
  gpf::EngineConfig config;
  bool stats_on = false, waves_on = false;

  [[gnu::noinline]] void run(gpf::Simulation& sim, double every, int samples) {
    gpf::StatsConfig sc;
    gpf::ChannelStatistics stats(sc, config);
    gpf::RunSummary summary(config);
    FanOut fanout(summary, stats);
    stats.begin(sim.time());
    summary.begin_sampling(sim.time());
    gpf::Snapshot snap;
    std::optional<gpf::WaveField> waves;
    double wave_every = 0, origin = sim.time();
    std::uint64_t wave_samples = 0;
    std::vector<gpf::DiskState> disks;
    if (waves_on) {
      sim.snapshot(snap);
      double sum = 0, sum2 = 0;
      for (double v : snap.vx) sum += v, sum2 += v * v;
      const double n = double(snap.vx.size()), mean = sum / n;
      gpf::WaveFieldConfig wc;
      wc.length = config.length;
      wc.width = config.width;
      wc.frame_velocity = mean;
      wc.origin_time = origin;
      wave_every = config.length / std::round(config.length) / std::sqrt(sum2 / n - mean * mean);
      wc.every = wave_every;
      waves.emplace(wc);
    }
    if (stats_on) sim.set_observer(&fanout);
    const double t0 = sim.time();
    for (int k = 1; k <= samples; ++k) {
      const double t = t0 + k * every;
      if (waves)
        for (double next; (next = origin + double(wave_samples) * wave_every) <= t;) {
          if (sim.time() < next) sim.advance_events_to(next);
          sim.states_at(next, disks);
          waves->sample(next, disks);
          ++wave_samples;
        }
      sim.advance_to(t);
      if (!stats_on) continue;
      sim.snapshot(snap);
      stats.sample(snap);
      summary.sample(snap);
    }
    sim.set_observer(nullptr);
    std::printf("samples %d wave samples %llu ", samples, (unsigned long long)wave_samples);
  }
};

}  // namespace

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: sampling_profile paper|wave WARMUP SAMPLES bare|stats|waves\n");
    return 2;
  }
  const std::string kind = argv[1], mode = argv[4];
  gpf::EngineConfig c;
  const double nu = kind == "paper" ? 0.56 : 0.2;
  c.particles = kind == "paper" ? 900 : 6000;
  c.width = 31;
  c.length = M_PI * c.particles / (4 * nu * c.width);
  c.e_n = c.e_w = 0.8;
  c.beta_w = 0.9;
  gpf::Simulation sim(c);
  sim.advance_collisions(static_cast<std::uint64_t>(std::atof(argv[2]) * c.particles));
  const double t0 = sim.time(), c0 = sim.collisions_per_particle();
  sim.advance_collisions(static_cast<std::uint64_t>(50.0 * c.particles));
  const double every = 2.5 * (sim.time() - t0) / (sim.collisions_per_particle() - c0);
  Sampler s{c, mode != "bare", mode == "waves"};
  const std::uint64_t before = sim.counters().collisions();
  s.run(sim, every, std::atoi(argv[3]));
  std::printf("collisions %llu E %.17g\n",
              (unsigned long long)(sim.counters().collisions() - before), sim.kinetic_energy());
  return 0;
}
