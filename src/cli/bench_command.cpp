// gpf bench: engine speed on the standard cases of the brief, one core, in collisions per
// second, with the memory per particle and the cost per collision against N, and what sampling
// (statistics, wave field) adds to the engine in two channels.
#include "cli/bench_command.hpp"

#include <fmt/core.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "common/channel_bins.hpp"
#include "engine/big_vector.hpp"
#include "engine/simulation.hpp"
#include "run/progress.hpp"
#include "run/run_job.hpp"
#include "run/run_schedule.hpp"
#include "run/sampling_stops.hpp"
#include "run/wave_output.hpp"
#include "scene/scene.hpp"
#include "stats/channel_statistics.hpp"
#include "stats/run_summary.hpp"
#include "stats/wave_field.hpp"

namespace gpf {
namespace {

struct BenchCase {
  std::string name;
  std::string what;
  EngineConfig config;
  double warmup_per_particle;  // let the flow develop before timing
  double target;               // collisions per second asked for (0: none)
};

EngineConfig periodic_elastic(int n, double nu) {
  EngineConfig c;
  c.particles = n;
  c.boundary_y = BoundaryY::periodic;
  c.gravity = 0;
  c.e_n = c.e_w = c.beta_w = 1;
  c.width = c.length = std::sqrt(M_PI * n / (4 * nu));
  return c;
}

EngineConfig paper_channel(double nu, double e_n, double beta_w) {
  EngineConfig c;
  c.particles = 900;
  c.width = 31;
  c.length = M_PI * c.particles / (4 * nu * c.width);
  c.e_n = c.e_w = e_n;
  c.beta_w = beta_w;
  c.gravity = 1;
  c.tc = 1e-5;
  return c;
}

struct Measurement {
  double rate = 0, ns_per_collision = 0, crossings = 0, stale = 0, bytes = 0;
};

Measurement measure(const EngineConfig& config, double warmup_per_particle, double seconds) {
  Simulation sim(config);
  sim.advance_collisions(static_cast<std::uint64_t>(warmup_per_particle * config.particles));
  const Counters start = sim.counters();
  const auto t0 = std::chrono::steady_clock::now();
  const std::uint64_t chunk = std::max<std::uint64_t>(20000, config.particles / 4);
  double elapsed = 0;
  do {
    sim.advance_collisions(chunk);
    elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  } while (elapsed < seconds);
  const Counters& end = sim.counters();
  const double n = static_cast<double>(end.collisions() - start.collisions());
  Measurement m;
  m.rate = n / elapsed;
  m.ns_per_collision = 1e9 * elapsed / n;
  m.crossings = (end.cell_crossings - start.cell_crossings) / n;
  m.stale = (end.stale_events - start.stale_events) / n;
  m.bytes = static_cast<double>(sim.memory_bytes()) / config.particles;
  return m;
}

// The fastest of the repeated measurements of one configuration (other jobs on the machine only
// ever slow a run down), and how much slower the slowest was: the spread says how far to trust
// the figure.
struct Repeated {
  Measurement best;
  double slowest = 0;  // time per collision
  int count = 0;
  void add(const Measurement& m) {
    if (count++ == 0 || m.rate > best.rate) best = m;
    slowest = std::max(slowest, m.ns_per_collision);
  }
  double spread() const { return slowest / best.ns_per_collision; }
};

// One configuration to measure: a case of the table or a row of the scaling list.
struct Job {
  const BenchCase* bench_case;  // null for a scaling row
  EngineConfig config;
  double warmup, seconds;
  Repeated result;
};

// What a million-disk run waits for: random cache lines from main memory. One chase through a
// random cycle of lines gives the latency of a load that depends on the last; kChains chases at
// once give how fast lines come when many are asked for together (as the engine's bucket
// prefetch asks), the bound on any event loop that needs a given number of random lines per
// collision.
struct MemoryProbe {
  double latency_ns = 0;  // per line, one chase
  double line_ns = 0;     // per line, kChains chases at once
  static constexpr int kChains = 32;
};

MemoryProbe probe_memory(std::size_t bytes) {
  struct alignas(64) Line {
    std::uint32_t next;
  };
  const std::size_t n = bytes / sizeof(Line);
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::shuffle(order.begin(), order.end(), std::mt19937_64(1));
  BigVector<Line> lines(n);  // huge pages, as the engine's arrays: no TLB miss on top
  for (std::size_t k = 0; k < n; ++k) lines[order[k]].next = order[(k + 1) % n];
  const auto ns_per_line = [&](int chains, std::size_t steps) {
    std::uint32_t at[MemoryProbe::kChains];
    for (int c = 0; c < chains; ++c) at[c] = order[c * (n / MemoryProbe::kChains)];
    const auto t0 = std::chrono::steady_clock::now();
    for (std::size_t s = 0; s < steps; ++s)
      for (int c = 0; c < chains; ++c) at[c] = lines[at[c]].next;
    const double ns =
        std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count();
    std::uint32_t sink = 0;
    for (int c = 0; c < chains; ++c) sink ^= at[c];
    asm volatile("" : : "r"(sink));  // the chases are the result: keep them
    return ns / (static_cast<double>(steps) * chains);
  };
  // Each chase starts n / kChains lines after the last along the cycle and stays short of the
  // next one's start: no line is read twice.
  MemoryProbe m;
  m.latency_ns = ns_per_line(1, std::min<std::size_t>(1000000, n / MemoryProbe::kChains));
  m.line_ns =
      ns_per_line(MemoryProbe::kChains, std::min<std::size_t>(100000, n / MemoryProbe::kChains));
  return m;
}

// --- sampling: the engine with what gpf run adds while it samples ----------------------------

// A channel of docs/performance.md#statistics, as a scene, so that the engine and the sampling
// intervals are those `gpf run` would use for it.
struct SampledCase {
  std::string name;
  std::string what;
  std::string scene;           // TOML text
  double warmup_per_particle;  // before timing
};

// CPU time of this thread: time the host gives other jobs does not count, which matters more
// for a ratio of two rates than for either alone.
double thread_seconds() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

// One simulation, warmed up once, then timed (CPU time of the thread) in alternating segments
// of the same length in simulated time: bare (no stops) and sampled, through gpf run's own
// schedule and sampling stops (snapshot, statistics and run summary every sample_every = 2.5
// collisions per particle, the collision observer on, the wave field on its own clock). Alternating
// makes a busy minute of the host slow both alike, so their ratio is steadier than either rate. The
// sampled values are not used.
struct SampledJob {
  const SampledCase* bench_case = nullptr;
  Scene scene;
  std::optional<Simulation> sim;
  double sample_every = 0;
  std::optional<ChannelStatistics> stats;
  std::optional<RunSummary> summary;
  std::optional<WaveField> waves;
  double wave_every = 0, wave_origin = 0;
  std::uint64_t wave_samples = 0;
  Snapshot snap;

  struct Round {
    double bare_rate = 0, sampled_rate = 0;
    double overhead() const { return bare_rate / sampled_rate - 1; }
  };
  std::vector<Round> rounds;

  void prepare() {
    sim.emplace(scene.engine);
    Simulation& s = *sim;
    s.advance_collisions(
        static_cast<std::uint64_t>(bench_case->warmup_per_particle * scene.engine.particles));
    // The rate of collisions per particle sets the sampling interval, as in gpf run.
    const double t0 = s.time(), c0 = s.collisions_per_particle();
    s.advance_collisions(static_cast<std::uint64_t>(50.0 * scene.engine.particles));
    sample_every = 2.5 * (s.time() - t0) / (s.collisions_per_particle() - c0);
    stats.emplace(scene.stats, scene.engine);
    stats->begin(s.time());
    summary.emplace(scene.engine);
    summary->begin_sampling(s.time());
    if (scene.waves.enabled) open_waves();
  }

  // The whole width only (the cases have no further bands): the interval in which the fastest
  // disks (|U - V| + sigma, V the mean flow) cross one column.
  void open_waves() {
    sim->snapshot(snap);
    const WaveClock wc = wave_clock(scene, snap, sample_every);
    wave_every = wc.every;
    wave_origin = sim->time();
    waves.emplace(wave_field_config(scene, wc, wave_origin));
  }

  // Advances by `samples` sampling intervals, sampling or not, through the run's own schedule
  // and sampling stops; returns the collisions.
  std::uint64_t advance(int samples, bool sampled) {
    Simulation& s = *sim;
    const std::uint64_t before = s.counters().collisions();
    const double t_start = s.time(), t_end = t_start + samples * sample_every;
    RunSchedule schedule;
    std::uint64_t taken = 0;
    SamplingStops stops(s, *stats, *summary, waves ? &*waves : nullptr);
    if (sampled) {
      stops.add_to(schedule,
                   {t_start, sample_every, &taken, wave_origin, wave_every, &wave_samples});
      stops.observe();
    }
    schedule.advance(s, t_end);
    stops.stop_observing();
    // The wave clock skips what was not sampled.
    if (waves && !sampled)
      wave_samples = std::max<std::uint64_t>(
          wave_samples, std::uint64_t(std::ceil((s.time() - wave_origin) / wave_every)));
    return s.counters().collisions() - before;
  }

  // Alternates bare and sampled segments of `segment` samples until each took `seconds`.
  void measure(double seconds) {
    const int segment = 20;
    double bare_s = 0, sampled_s = 0;
    std::uint64_t bare_n = 0, sampled_n = 0;
    while (bare_s < seconds || sampled_s < seconds) {
      for (const bool sampled : {false, true}) {
        const double t0 = thread_seconds();
        const std::uint64_t n = advance(segment, sampled);
        const double dt = thread_seconds() - t0;
        (sampled ? sampled_s : bare_s) += dt;
        (sampled ? sampled_n : bare_n) += n;
      }
    }
    rounds.push_back({double(bare_n) / bare_s, double(sampled_n) / sampled_s});
  }
};

}  // namespace

int run_bench(const BenchOptions& options) {
  const std::vector<BenchCase> cases = {
      {"a", "periodic elastic, nu = 0.70", periodic_elastic(10000, 0.70), 5, 5e6},
      {"b", "periodic elastic, nu = 0.70", periodic_elastic(1000000, 0.70), 2, 2e6},
      {"c", "paper channel nu=0.56 e_n=0.8 beta_w=0.9", paper_channel(0.56, 0.8, 0.9), 2000, 3e6},
      {"d", "dilute channel nu=0.015 e_n=0.99 beta_w=0.1", paper_channel(0.015, 0.99, 0.1), 2000,
       1e6},
  };
  std::vector<Job> jobs;
  for (const auto& c : cases)
    if (options.only.empty() || options.only == c.name)
      jobs.push_back({&c, c.config, c.warmup_per_particle, options.seconds, {}});
  const bool scaling = options.only.empty() || options.only == "scaling";
  const bool memory = options.only.empty() || options.only == "memory";
  if (scaling)
    for (int n : {1000, 10000, 100000, 1000000})
      jobs.push_back({nullptr, periodic_elastic(n, 0.70), 2, options.seconds / 2, {}});
  const std::vector<SampledCase> sampled_cases = {
      {"sc", "paper channel (c) + statistics",
       "name = \"sc\"\n[system]\nparticles = 900\nwidth = 31\narea_fraction = 0.56\n"
       "[collisions]\ne_n = 0.8\nbeta_w = 0.9\n",
       2000},
      {"sw", "wave channel nu=0.2 + statistics + waves",
       "name = \"sw\"\n[system]\nparticles = 6000\nwidth = 31\narea_fraction = 0.2\n"
       "[collisions]\ne_n = 0.8\nbeta_w = 0.9\n[waves]\nenabled = true\n",
       3000},
  };
  std::vector<SampledJob> sampled_jobs;
  for (const auto& c : sampled_cases)
    if (options.only.empty() || options.only == c.name || options.only == "sampling") {
      SampledJob& job = sampled_jobs.emplace_back();
      job.bench_case = &c;
      job.scene = parse_scene(c.scene, "bench " + c.name);
    }
  if (jobs.empty() && sampled_jobs.empty() && !memory) {
    fmt::print(stderr,
               "gpf: error: --only {} is not a case; allowed: a, b, c, d, scaling, memory, "
               "sc, sw, sampling\n",
               options.only);
    return 2;
  }
  const int repeat = std::max(1, options.repeat);
  if (!jobs.empty() || !sampled_jobs.empty()) {
    fmt::print("gpf bench: one thread, {:.1f} s per case after warmup", options.seconds);
    if (repeat > 1)
      fmt::print(
          ", best of {} rounds over all cases (spread: slowest / fastest time per collision)",
          repeat);
    fmt::print("\n");
  }
  std::fflush(stdout);
  // Round by round over all cases rather than each case K times in a row: a minute in which the
  // host is busy then slows one measurement of every case, not every measurement of one case.
  const bool show_rounds = repeat > 1 && Progress::wanted(options.quiet);
  for (int round = 0; round < repeat; ++round) {
    if (show_rounds) {
      fmt::print(stderr, "\rround {} of {}", round + 1, repeat);
      std::fflush(stderr);
    }
    for (Job& job : jobs) job.result.add(measure(job.config, job.warmup, job.seconds));
    for (SampledJob& job : sampled_jobs) {
      if (!job.sim) job.prepare();
      job.measure(options.seconds / 2);
    }
  }
  if (show_rounds) fmt::print(stderr, "\r{:24}\r", "");
  const char* spread_head = repeat > 1 ? "  spread" : "";
  bool header = false;
  for (const Job& job : jobs) {
    if (!job.bench_case) continue;
    if (!header)
      fmt::print("{:<4}{:<44}{:>9}{:>12}{:>10}{:>9}{:>10}{:>8}{:>8}{}\n", "", "case", "N", "coll/s",
                 "target", "ns/coll", "B/disk", "cross", "stale", spread_head);
    header = true;
    const BenchCase& c = *job.bench_case;
    const Measurement& m = job.result.best;
    fmt::print("{:<4}{:<44}{:>9}{:>12.3g}{:>10.2g}{:>9.0f}{:>10.0f}{:>8.2f}{:>8.2f}", c.name,
               c.what, c.config.particles, m.rate, c.target, m.ns_per_collision, m.bytes,
               m.crossings, m.stale);
    if (repeat > 1) fmt::print("{:>8.2f}", job.result.spread());
    fmt::print("\n");
  }
  if (scaling) {
    fmt::print("\ncost per collision against N (periodic elastic, nu = 0.70):\n");
    fmt::print("{:>9}{:>12}{:>10}{:>16}{}\n", "N", "coll/s", "ns/coll", "ns/coll/log2N",
               spread_head);
    const Job* first = nullptr;
    const Job* last = nullptr;
    for (const Job& job : jobs) {
      if (job.bench_case) continue;
      if (!first) first = &job;
      last = &job;
      const Measurement& m = job.result.best;
      const int n = job.config.particles;
      fmt::print("{:>9}{:>12.3g}{:>10.0f}{:>16.1f}", n, m.rate, m.ns_per_collision,
                 m.ns_per_collision / std::log2(n));
      if (repeat > 1) fmt::print("{:>8.2f}", job.result.spread());
      fmt::print("\n");
    }
    // The scaling criterion in one line: the cost may grow no faster than log N.
    if (first != last) {
      const int n0 = first->config.particles, n1 = last->config.particles;
      const double cost = last->result.best.ns_per_collision / first->result.best.ns_per_collision;
      const double log_n = std::log(double(n1)) / std::log(double(n0));
      fmt::print("from N = {} to {}: cost per collision x{:.2f}, log N x{:.2f}: {}\n", n0, n1, cost,
                 log_n, cost <= log_n ? "within log N" : "grows faster than log N");
    }
  }
  if (!sampled_jobs.empty()) {
    fmt::print(
        "\nsampling as gpf run does it (snapshot, statistics, run summary every 2.5 collisions per "
        "particle, wave field on its clock) against the bare engine, alternating segments, CPU "
        "time{}:\n",
        repeat > 1 ? "; rates: fastest round, overhead: range over the rounds" : "");
    fmt::print("{:<4}{:<44}{:>9}{:>12}{:>12}{:>9}{:>9}{:>16}\n", "", "case", "N", "bare c/s",
               "sampled c/s", "ns bare", "ns samp", "overhead");
    for (const SampledJob& job : sampled_jobs) {
      double bare = 0, sampled = 0, lo = 0, hi = 0;
      for (std::size_t r = 0; r < job.rounds.size(); ++r) {
        const auto& x = job.rounds[r];
        bare = std::max(bare, x.bare_rate);
        sampled = std::max(sampled, x.sampled_rate);
        lo = r == 0 ? x.overhead() : std::min(lo, x.overhead());
        hi = r == 0 ? x.overhead() : std::max(hi, x.overhead());
      }
      const std::string overhead = job.rounds.size() > 1
                                       ? fmt::format("{:.0f}-{:.0f} %", 100 * lo, 100 * hi)
                                       : fmt::format("{:.0f} %", 100 * lo);
      fmt::print("{:<4}{:<44}{:>9}{:>12.3g}{:>12.3g}{:>9.0f}{:>9.0f}{:>16}\n", job.bench_case->name,
                 job.bench_case->what, job.scene.engine.particles, bare, sampled, 1e9 / bare,
                 1e9 / sampled, overhead);
    }
  }
  if (memory) {
    // 256 MB: far beyond the caches, about the size of case (b)'s arrays.
    const MemoryProbe m = probe_memory(std::size_t(256) << 20);
    fmt::print(
        "{}main memory (random 64-byte lines in 256 MB): {:.0f} ns per dependent load, "
        "{:.1f} ns per line with {} loads in flight\n",
        jobs.empty() ? "" : "\n", m.latency_ns, m.line_ns, MemoryProbe::kChains);
  }
  std::fflush(stdout);
  return 0;
}

}  // namespace gpf
