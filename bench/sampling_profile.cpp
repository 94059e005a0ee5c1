// Fixed-work run of gpf run's sampling phase for instruction counts (valgrind --tool=callgrind):
// a channel warmed up, then a fixed number of sample intervals (2.5 collisions per particle
// each), bare or through gpf run's own schedule and sampling stops (snapshot, ChannelStatistics,
// RunSummary, the collision observer, and for the wave channel the wave field on its own
// clock), as `gpf bench --only sampling` times it. Observing never changes the trajectory, so
// the modes' difference is the sampling's cost.
// Usage: sampling_profile paper|wave WARMUP_PER_PARTICLE SAMPLES bare|stats
//   valgrind --tool=callgrind --callgrind-out-file=cg.out --toggle-collect='*run_sampling*'
//       build/sampling_profile paper 2000 400 stats
// (--toggle-collect leaves the warm-up out: run_sampling is in an anonymous namespace, hence
// the leading *; callgrind_annotate --inclusive=yes splits the rest.)
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>

#include "engine/simulation.hpp"
#include "run/run_schedule.hpp"
#include "run/sampling_stops.hpp"
#include "run/wave_output.hpp"
#include "scene/scene.hpp"
#include "stats/channel_statistics.hpp"
#include "stats/run_summary.hpp"
#include "stats/wave_field.hpp"

namespace {

// The channels of gpf bench's sampling cases (sc, sw).
gpf::Scene scene_of(const std::string& kind) {
  const std::string text =
      kind == "paper"
          ? "name = \"sc\"\n[system]\nparticles = 900\nwidth = 31\narea_fraction = 0.56\n"
            "[collisions]\ne_n = 0.8\nbeta_w = 0.9\n"
          : "name = \"sw\"\n[system]\nparticles = 6000\nwidth = 31\narea_fraction = 0.2\n"
            "[collisions]\ne_n = 0.8\nbeta_w = 0.9\n[waves]\nenabled = true\n";
  return gpf::parse_scene(text, "sampling_profile " + kind);
}

[[gnu::noinline]] void run_sampling(const gpf::Scene& scene, gpf::Simulation& sim, double every,
                                    int samples, bool sampled) {
  gpf::ChannelStatistics stats(scene.stats, scene.engine);
  gpf::RunSummary summary(scene.engine);
  stats.begin(sim.time());
  summary.begin_sampling(sim.time());
  std::optional<gpf::WaveField> waves;
  gpf::WaveClock wc{};
  if (scene.waves.enabled) {
    gpf::Snapshot snap;
    sim.snapshot(snap);
    wc = gpf::wave_clock(scene, snap, every);
    waves.emplace(gpf::wave_field_config(scene, wc, sim.time()));
  }
  gpf::RunSchedule schedule;
  std::uint64_t taken = 0, wave_samples = 0;
  gpf::SamplingStops stops(sim, stats, summary, waves ? &*waves : nullptr);
  if (sampled) {
    stops.add_to(schedule, {sim.time(), every, &taken, sim.time(), wc.every, &wave_samples});
    stops.observe();
  }
  schedule.advance(sim, sim.time() + samples * every);
  stops.stop_observing();
  std::printf("samples %llu wave samples %llu ", (unsigned long long)taken,
              (unsigned long long)wave_samples);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: sampling_profile paper|wave WARMUP SAMPLES bare|stats\n");
    return 2;
  }
  const std::string kind = argv[1], mode = argv[4];
  const gpf::Scene scene = scene_of(kind);
  gpf::Simulation sim(scene.engine);
  const int n = scene.engine.particles;
  sim.advance_collisions(static_cast<std::uint64_t>(std::atof(argv[2]) * n));
  const double t0 = sim.time(), c0 = sim.collisions_per_particle();
  sim.advance_collisions(static_cast<std::uint64_t>(50.0 * n));
  const double every = 2.5 * (sim.time() - t0) / (sim.collisions_per_particle() - c0);
  const std::uint64_t before = sim.counters().collisions();
  run_sampling(scene, sim, every, std::atoi(argv[3]), mode != "bare");
  std::printf("collisions %llu E %.17g\n",
              (unsigned long long)(sim.counters().collisions() - before), sim.kinetic_energy());
  return 0;
}
