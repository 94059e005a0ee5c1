#include "cli/run_command.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>

#include "cli/progress.hpp"
#include "engine/simulation.hpp"
#include "io/atomic_file.hpp"
#include "io/scene.hpp"
#include "stats/run_summary.hpp"

#ifndef GPF_VERSION
#define GPF_VERSION "unknown"
#endif

namespace gpf {
namespace {

using Json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

void print_error(const std::string& message) {
  fmt::print(stderr, "gpf: error: {}\n", message);
}

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Temperature per degree of freedom about the instantaneous mean velocity.
double snapshot_temperature(const Snapshot& s) {
  const size_t n = s.vx.size();
  if (n == 0) return 0;
  double mx = 0, my = 0;
  for (size_t i = 0; i < n; ++i) mx += s.vx[i], my += s.vy[i];
  mx /= double(n), my /= double(n);
  double sum2 = 0;
  for (size_t i = 0; i < n; ++i)
    sum2 += (s.vx[i] - mx) * (s.vx[i] - mx) + (s.vy[i] - my) * (s.vy[i] - my);
  return sum2 / (2.0 * double(n));
}

// Enskog collision frequency per particle, omega = 2 sqrt(pi) n d g0 sqrt(T/m), with Henderson's
// g0. Used for the sampling interval only when the warmup is too short to measure the rate.
double enskog_collision_rate(const Scene& scene, double temperature) {
  const double nu = scene.area_fraction;
  const double n = scene.engine.particles / (scene.engine.length * scene.engine.width);
  const double g0 = (1 - 7 * nu / 16) / ((1 - nu) * (1 - nu));
  return 2 * std::sqrt(std::numbers::pi) * n * g0 * std::sqrt(temperature);
}

// Runs collisions in chunks until the engine's collisions per particle reach cpp_target,
// redrawing the progress line between chunks. Chunks aim at ~0.1 s so that the line stays live.
class Stepper {
 public:
  Stepper(Simulation& sim, Progress& progress) : sim_(sim), progress_(progress) {}

  void advance_until(double cpp_target, const char* phase, double phase_origin,
                     double phase_length) {
    const double n = sim_.size();
    while (sim_.collisions_per_particle() < cpp_target) {
      // Each pair collision adds 2 / N to the count, so this many events is the least needed.
      const double needed = std::ceil((cpp_target - sim_.collisions_per_particle()) * n / 2);
      const auto step = std::uint64_t(std::clamp(needed, 1.0, double(chunk_)));
      const std::uint64_t before = sim_.counters().collisions();
      const auto start = Clock::now();
      sim_.advance_collisions(step);
      const std::uint64_t done = sim_.counters().collisions() - before;
      if (done == 0)
        throw std::runtime_error(fmt::format(
            "the simulation ran out of events at t = {:.6g}: no further collision can happen",
            sim_.time()));
      const double dt = seconds_since(start);
      if (dt > 0) chunk_ = std::uint64_t(std::clamp(0.1 * double(done) / dt, 1e3, 1e7));
      progress_.update(phase, sim_.collisions_per_particle() - phase_origin, phase_length,
                       sim_.counters().collisions());
    }
  }

 private:
  Simulation& sim_;
  Progress& progress_;
  std::uint64_t chunk_ = 20000;
};

template <class T>
Json optional_json(const std::optional<T>& v) {
  return v ? Json(*v) : Json(nullptr);
}

struct RateEstimate {
  double rate = 0;  // collisions per particle per unit time
  std::string method;
};

Json summary_json(const Scene& scene, const Simulation& sim, const RunSummaryResult& r,
                  double wall_seconds, double sample_every, bool sample_every_automatic,
                  const std::optional<RateEstimate>& rate_estimate) {
  const EngineConfig& e = scene.engine;
  Json j;
  j["name"] = scene.name;
  j["version"] = GPF_VERSION;
  j["units"] =
      "engine units: d = m = 1, g as given; time in sqrt(d/g) (with gravity off, velocities in "
      "sqrt(T0/m))";
  j["seed"] = e.seed;
  j["particles"] = e.particles;
  j["length"] = e.length;
  j["width"] = e.width;
  j["area_fraction"] = scene.area_fraction;
  j["collisions"] = sim.counters().collisions();
  j["pair_collisions"] = sim.counters().pair_collisions;
  j["wall_collisions"] = sim.counters().wall_collisions;
  j["collisions_per_particle"] = sim.collisions_per_particle();
  j["time"] = sim.time();
  j["wall_seconds"] = wall_seconds;
  j["collisions_per_second"] =
      wall_seconds > 0 ? Json(double(sim.counters().collisions()) / wall_seconds) : Json(nullptr);
  j["temperature"] = optional_json(r.temperature);
  j["temperature_definition"] =
      "time average of sum |v - V(t)|^2 / (2 N), V(t) the instantaneous mean velocity of all "
      "disks";
  j["pressure"] = optional_json(r.pressure);
  j["pressure_Z"] = optional_json(r.pressure_Z);
  j["collision_rate"] = optional_json(r.collision_rate);
  j["tc_fraction"] = optional_json(r.tc_fraction);
  j["energy_drift"] = optional_json(r.energy_drift);
  j["wall_momentum_rate"] = optional_json(r.wall_momentum_rate);
  j["wall_momentum_ratio"] = optional_json(r.wall_momentum_ratio);
  j["mean_velocity_x"] = optional_json(r.mean_velocity_x);
  j["pair_loss_rate"] = optional_json(r.pair_loss_rate);
  j["wall_loss_rate"] = optional_json(r.wall_loss_rate);
  j["energy_balance_ratio"] = optional_json(r.energy_balance_ratio);
  j["sampling"] = {
      {"samples", r.samples},
      {"time", r.sampling_time},
      {"sample_every", sample_every},
      {"sample_every_automatic", sample_every_automatic},
      {"collision_rate_estimate", rate_estimate ? Json(rate_estimate->rate) : Json(nullptr)},
      {"collision_rate_estimate_method",
       rate_estimate ? Json(rate_estimate->method) : Json(nullptr)},
      {"pair_collisions", r.pair_collisions},
      {"wall_collisions", r.wall_collisions},
      {"tc_elastic", r.tc_elastic},
  };
  j["scene"] = {
      {"file", scene.path.string()},
      {"overrides", scene.overrides},
      {"name", scene.name},
      {"system",
       {{"particles", e.particles},
        {"width", e.width},
        {"area_fraction", scene.area_fraction},
        {"boundary_y", e.boundary_y == BoundaryY::walls ? "walls" : "periodic"},
        {"gravity", e.gravity},
        {"seed", e.seed},
        {"temperature", e.temperature},
        {"cell_size", e.cell_size}}},
      {"collisions", {{"e_n", e.e_n}, {"e_w", e.e_w}, {"beta_w", e.beta_w}, {"tc", e.tc}}},
      {"run",
       {{"warmup", scene.run.warmup},
        {"sample", scene.run.sample},
        {"sample_every", scene.run.sample_every}}},
  };
  return j;
}

}  // namespace

int run_command(const RunOptions& options) {
  Scene scene;
  try {
    scene = load_scene(options.scene, options.overrides);
  } catch (const SceneError& e) {
    print_error(e.what());
    return kExitUsage;
  }

  std::unique_ptr<Simulation> sim;
  try {
    sim = std::make_unique<Simulation>(scene.engine);
  } catch (const std::invalid_argument& e) {
    // The scene passed its own checks, so this is a rule only the engine knows.
    print_error(
        fmt::format("{}: the engine rejects this scene: {}", scene.path.string(), e.what()));
    return kExitUsage;
  } catch (const std::exception& e) {  // e.g. out of memory for a huge N
    print_error(fmt::format("{}: cannot set up the simulation: {}", scene.path.string(), e.what()));
    return kExitFailure;
  }

  // Created before the run, so that an unwritable place fails now rather than after hours.
  const std::filesystem::path out_dir =
      options.out.empty() ? std::filesystem::path("renders") / scene.name : options.out;
  try {
    std::filesystem::create_directories(out_dir);
  } catch (const std::filesystem::filesystem_error& e) {
    print_error(fmt::format("cannot create the output directory {}: {}", out_dir.string(),
                            e.code().message()));
    return kExitFailure;
  }

  try {
    const auto start = Clock::now();
    Progress progress(Progress::wanted(options.quiet));
    Stepper stepper(*sim, progress);
    RunSummary summary(scene.engine);
    summary.start_run(sim->kinetic_energy());
    Snapshot snap;

    // Warmup. Unless sample_every is given, its last stretch measures the collision rate that
    // sets the sampling interval: rate_window collisions per particle, 1% of the warmup
    // clamped to [2, 50], enough events for a few-percent estimate at N ~ 1000.
    const double warmup = scene.run.warmup;
    const bool automatic = scene.run.sample_every == 0;
    const double rate_window = std::clamp(0.01 * warmup, 2.0, 50.0);
    std::optional<RateEstimate> estimate;
    if (automatic && warmup >= rate_window) {
      stepper.advance_until(warmup - rate_window, "warmup", 0, warmup);
      const double t0 = sim->time(), c0 = sim->collisions_per_particle();
      stepper.advance_until(warmup, "warmup", 0, warmup);
      const double t1 = sim->time(), c1 = sim->collisions_per_particle();
      if (t1 > t0)
        estimate = RateEstimate{(c1 - c0) / (t1 - t0),
                                fmt::format("measured over the last {:.4g} collisions per "
                                            "particle of the warmup",
                                            c1 - c0)};
    } else {
      stepper.advance_until(warmup, "warmup", 0, warmup);
    }
    if (automatic && !estimate) {
      sim->snapshot(snap);
      estimate = RateEstimate{enskog_collision_rate(scene, snapshot_temperature(snap)),
                              "Enskog, from the temperature at the end of the warmup"};
    }
    double sample_every = scene.run.sample_every;
    if (automatic) {
      if (!(estimate->rate > 0) || !std::isfinite(estimate->rate))
        throw std::runtime_error(
            "cannot choose the sampling interval automatically: no collision rate could be "
            "estimated; set run.sample_every");
      // Two samples per mean free time: close enough to resolve the dynamics, far enough apart
      // that consecutive samples are not nearly identical.
      sample_every = 0.5 / estimate->rate;
    }

    // Sampling at fixed time intervals until the collision target is reached.
    const double origin = sim->collisions_per_particle();
    const double target = origin + scene.run.sample;
    const double t_begin = sim->time();
    sim->set_observer(&summary);
    summary.begin_sampling(t_begin);
    std::uint64_t step = 0, idle = 0;
    while (sim->collisions_per_particle() < target) {
      const std::uint64_t before = sim->counters().collisions();
      ++step;
      sim->advance_to(t_begin + double(step) * sample_every);  // no drift from summing steps
      sim->snapshot(snap);
      summary.sample(snap);
      progress.update("sample", sim->collisions_per_particle() - origin, scene.run.sample,
                      sim->counters().collisions());
      idle = sim->counters().collisions() == before ? idle + 1 : 0;
      if (idle >= 1000000)
        throw std::runtime_error(fmt::format(
            "no collision in the last {} sampling intervals (t = {:.6g}); the run cannot reach "
            "its target",
            idle, sim->time()));
    }
    summary.end_sampling(sim->time());
    sim->set_observer(nullptr);
    summary.end_run(sim->kinetic_energy());
    const double wall_seconds = seconds_since(start);
    progress.finish();

    const Json json = summary_json(scene, *sim, summary.result(), wall_seconds, sample_every,
                                   automatic, estimate);
    const auto summary_path = out_dir / "summary.json";
    write_file_atomically(summary_path, json.dump(2) + "\n");
    if (!options.quiet) {
      fmt::print("gpf: {}: {:.6g} collisions per particle in {:.3g} s ({:.3g} collisions/s)\n",
                 scene.name, sim->collisions_per_particle(), wall_seconds,
                 wall_seconds > 0 ? double(sim->counters().collisions()) / wall_seconds : 0.0);
      fmt::print("gpf: wrote {}\n", summary_path.string());
    }
  } catch (const std::exception& e) {
    print_error(e.what());
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace gpf
