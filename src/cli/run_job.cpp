#include "cli/run_job.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "cli/frame_session.hpp"
#include "cli/progress.hpp"
#include "engine/archive.hpp"
#include "engine/simulation.hpp"
#include "h5md/h5md_file.hpp"
#include "io/atomic_file.hpp"
#include "render/frame/frame_renderer.hpp"
#include "render/output/frame_sink.hpp"
#include "scene/schema.hpp"
#include "stats/channel_statistics.hpp"
#include "stats/run_summary.hpp"
#include "stats/time_series.hpp"

#ifndef GPF_VERSION
#define GPF_VERSION "unknown"
#endif

namespace gpf {
namespace {

using Json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

constexpr char kCheckpointName[] = "checkpoint.gpf";
constexpr char kTrajectoryName[] = "trajectory.partial";
// 2: RunClock gained the [render] frame counter and colour range.
// 3: the frames' session state (co-moving offset, overlay window, space-time rows).
// 4: engine state version 4 (64-byte disk records); the file ends in a checksum.
// 5: engine state version 5 (each disk's slot in its cell kept in its record).
constexpr std::uint32_t kCheckpointVersion = 5;
// The file's last 16 bytes: this tag and the FNV-1a hash of everything before it, so that a
// damaged file is refused as a whole instead of restoring a state that is subtly wrong (or
// that makes the engine read out of bounds).
constexpr char kChecksumTag[] = "GPFSUM01";
constexpr std::size_t kTrailerBytes = 8 + sizeof(std::uint64_t);

std::uint64_t fnv1a(const char* data, std::size_t n) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (std::size_t k = 0; k < n; ++k)
    h = (h ^ static_cast<unsigned char>(data[k])) * 0x100000001b3ULL;
  return h;
}
// Collisions per particle between warm-up time-series points, and samples per time-series
// point while sampling: the series resolves the approach to steady state without growing
// beyond ~1e5 points even for long runs.
constexpr double kWarmupStepMax = 10;
constexpr std::uint64_t kSamplesPerSeriesPoint = 20;
// The steady-state test reads the whole series: run it every few steps, not every one.
constexpr std::uint64_t kSteadyCheckEvery = 20;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

StatsConfig stats_config(const Scene& scene) {
  const StatsSettings& s = scene.stats;
  StatsConfig c;
  c.bins = s.bins;
  c.mean = s.mean;
  c.u_hist_bins = s.u_hist_bins;
  c.u_hist_max = s.u_hist_max;
  c.cx_hist_bins = s.cx_hist_bins;
  c.cx_min = s.cx_min;
  c.cx_max = s.cx_max;
  c.pair_range = s.pair_range;
  c.pair_resolution = s.pair_resolution;
  c.blocks = s.blocks;
  return c;
}

RunScales run_scales(const EngineConfig& e) {
  const bool g = e.gravity > 0;
  return {e.width, g ? std::sqrt(e.gravity * e.width) : std::sqrt(e.temperature),
          g ? e.gravity * e.width : e.temperature, g};
}

// Enskog collision frequency per particle, 2 sqrt(pi) n d g0 sqrt(T/m), Henderson's g0: the
// first guess of the warm-up step before any rate is measured.
double enskog_rate(const Scene& scene, double temperature) {
  const double nu = scene.area_fraction;
  const double n = scene.engine.particles / (scene.engine.length * scene.engine.width);
  return 2 * std::sqrt(std::numbers::pi) * n * henderson_g0(nu) * std::sqrt(temperature);
}

class FanOut : public CollisionObserver {
 public:
  FanOut(CollisionObserver& a, CollisionObserver& b) : a_(a), b_(b) {}
  void on_collision(const CollisionRecord& c) override {
    a_.on_collision(c);
    b_.on_collision(c);
  }

 private:
  CollisionObserver& a_;
  CollisionObserver& b_;
};

void put_string(ArchiveWriter& w, const std::string& s) {
  w.put(std::vector<char>(s.begin(), s.end()));
}
std::string get_string(ArchiveReader& r) {
  std::vector<char> v;
  r.get(v);
  return std::string(v.begin(), v.end());
}

// The part of a checkpoint that says what was run: the scene and the command line.
struct CheckpointHeader {
  std::string text, scene_path, command_line;
  std::vector<std::string> overrides;
};

CheckpointHeader read_checkpoint_header(ArchiveReader& r) {
  r.expect("GPFCHECK");
  std::uint32_t version = 0;
  r.get(version);
  if (version != kCheckpointVersion) throw std::runtime_error("written by another version of gpf");
  CheckpointHeader h;
  h.text = get_string(r);
  h.scene_path = get_string(r);
  std::uint64_t n_overrides = 0;
  r.get(n_overrides);
  for (std::uint64_t k = 0; k < n_overrides && k < 100000; ++k)
    h.overrides.push_back(get_string(r));
  h.command_line = get_string(r);
  return h;
}

}  // namespace

struct RunJob::State {
  Scene scene;
  std::filesystem::path out;
  std::string command_line;
  std::optional<Simulation> sim;
  ChannelStatistics stats;
  TimeSeries series;
  RunSummary summary;
  FanOut fanout{summary, stats};
  RunClock clock;
  std::FILE* trajectory = nullptr;          // frames as they come, copied into run.h5 at the end
  std::unique_ptr<FrameSession> renderer;   // with [render] every > 0
  std::unique_ptr<render::FrameSink> sink;  // PNG files and movie of its frames
  Snapshot snap;
  Clock::time_point session_start = Clock::now(), last_checkpoint = Clock::now();

  State(const Scene& sc, std::filesystem::path dir, std::string cmd)
      : scene(sc),
        out(std::move(dir)),
        command_line(std::move(cmd)),
        stats(stats_config(sc), sc.engine),
        series(sc.engine),
        summary(sc.engine) {}
  ~State() {
    if (trajectory) std::fclose(trajectory);
  }

  std::filesystem::path checkpoint_path() const { return out / kCheckpointName; }
  std::filesystem::path trajectory_path() const { return out / kTrajectoryName; }

  void open_trajectory(bool truncate_to_checkpoint) {
    if (!(scene.output.trajectory_every > 0)) return;
    const auto path = trajectory_path();
    if (truncate_to_checkpoint) {
      // Frames written after the checkpoint are redone by the resumed run.
      std::error_code ec;
      std::filesystem::resize_file(path, clock.trajectory_bytes, ec);
      if (ec)
        throw std::runtime_error(
            fmt::format("cannot resume the trajectory {}: {}", path.string(), ec.message()));
      trajectory = std::fopen(path.c_str(), "ab");
    } else {
      trajectory = std::fopen(path.c_str(), "wb");
    }
    if (!trajectory) throw std::runtime_error(fmt::format("cannot write {}", path.string()));
  }

  void write_frame() {
    Simulation& s = *sim;
    s.snapshot(snap);
    const std::int64_t step = std::int64_t(s.counters().collisions());
    const std::size_t n = snap.x.size();
    bool ok = std::fwrite(&step, sizeof step, 1, trajectory) == 1 &&
              std::fwrite(&snap.time, sizeof(double), 1, trajectory) == 1;
    for (const auto* v : {&snap.x, &snap.y, &snap.vx, &snap.vy})
      ok = ok && std::fwrite(v->data(), sizeof(double), n, trajectory) == n;
    if (!ok) throw std::runtime_error(fmt::format("cannot write {}", trajectory_path().string()));
    clock.trajectory_bytes += sizeof step + sizeof(double) * (1 + 4 * n);
    ++clock.frames;
  }

  // Opens the font and the GL context before the first collision, so that a machine that
  // cannot draw fails at once rather than after hours of simulation.
  void open_renderer(bool resuming) {
    const RenderSettings& r = scene.render;
    if (!(r.every > 0)) return;
    renderer = std::make_unique<FrameSession>(scene);
    if (clock.render_range_fixed) renderer->renderer().fix_range(clock.render_lo, clock.render_hi);
    if (!resuming) {
      // A new run into a folder used before: its diagram must not be taken for this run's.
      std::error_code ignored;
      std::filesystem::remove(spacetime_path(), ignored);
    }
    open_frame_sink(resuming);
  }

  // Frames go to worker threads (PNG files, the movie's encoder) while the run goes on;
  // docs/scenes.md [movie] describes the movie's parts and how a resumed run completes it.
  void open_frame_sink(bool resuming) {
    render::FrameSinkOptions o;
    o.dir = out;
    o.png = scene.render.frames;
    o.movie = scene.movie.enabled;
    o.fps = scene.movie.fps;
    o.movie_options.crf = scene.movie.crf;
    o.movie_options.preset = scene.movie.preset;
    sink = std::make_unique<render::FrameSink>(o, clock.render_frames, resuming);
  }

  void render_frame() {
    Simulation& s = *sim;
    s.snapshot(snap);
    const render::Image& image = renderer->draw(snap, s.collisions_per_particle());
    sink->add(image, clock.render_frames);
    ++clock.render_frames;
    clock.render_range_fixed = true;
    clock.render_lo = renderer->renderer().range_lo();
    clock.render_hi = renderer->renderer().range_hi();
  }

  std::filesystem::path spacetime_path() const { return out / "spacetime.png"; }

  // Advances to time t, stopping on the way for every trajectory frame and every rendered frame
  // (the next stop is the earlier of the two; a time shared by both is one stop).
  void advance_to(double t) {
    constexpr double never = std::numeric_limits<double>::infinity();
    const double traj_every = scene.output.trajectory_every;
    const double render_every = renderer ? scene.render.every : 0;
    for (;;) {
      const double next_traj = traj_every > 0 ? double(clock.frames) * traj_every : never;
      const double next_render =
          render_every > 0 ? double(clock.render_frames) * render_every : never;
      const double next = std::min(next_traj, next_render);
      if (!(next <= t)) break;
      sim->advance_to(std::max(sim->time(), next));
      if (next_traj == next) write_frame();
      if (next_render == next) render_frame();
    }
    sim->advance_to(t);
  }

  void record_series() {
    sim->snapshot(snap);
    series.sample(snap, sim->counters());
    ++clock.series_points;
  }

  void save_checkpoint() {
    // The frames counted in the checkpoint must be on disk (and the movie's part closed) first.
    if (sink) sink->checkpoint();
    if (trajectory && (std::fflush(trajectory) != 0 || ::fsync(fileno(trajectory)) != 0))
      throw std::runtime_error(fmt::format("cannot write {}", trajectory_path().string()));
    clock.wall_seconds += seconds_since(session_start);
    session_start = Clock::now();
    std::ostringstream bytes;
    ArchiveWriter w(bytes);
    w.tag("GPFCHECK");
    w.put(kCheckpointVersion);
    put_string(w, scene.text);
    put_string(w, scene.path.string());
    w.put(std::uint64_t(scene.overrides.size()));
    for (const auto& o : scene.overrides) put_string(w, o);
    put_string(w, command_line);
    w.put(clock);
    sim->save(bytes);
    stats.save(bytes);
    series.save(bytes);
    summary.save(bytes);
    if (renderer) renderer->save(w);
    w.tag("GPFCKEND");
    std::string file = std::move(bytes).str();  // no copy of a state that may be 100s of MB
    const std::uint64_t sum = fnv1a(file.data(), file.size());
    file.append(kChecksumTag, 8);
    file.append(reinterpret_cast<const char*>(&sum), sizeof sum);
    write_file_atomically(checkpoint_path(), file);
    last_checkpoint = Clock::now();
    // The diagram so far, so that a long run shows its waves before it ends.
    if (renderer) renderer->write_spacetime(spacetime_path());
  }

  void maybe_checkpoint() {
    const double every = scene.output.checkpoint_every;
    if (every > 0 && seconds_since(last_checkpoint) >= every) save_checkpoint();
  }

  void warmup(Progress& progress) {
    const RunSettings& run = scene.run;
    Simulation& s = *sim;
    const double target = run.warmup_auto ? run.warmup_max : run.warmup;
    const double step_cpp =
        std::clamp((run.warmup_auto ? run.steady_window : run.warmup) / 200, 0.5, kWarmupStepMax);
    if (clock.warmup_chunk_dt == 0) {
      clock.warmup_chunk_dt = step_cpp / enskog_rate(scene, scene.engine.temperature);
      record_series();  // the state at t = 0
    }
    while (s.collisions_per_particle() < target) {
      const double t0 = s.time(), c0 = s.collisions_per_particle();
      advance_to(t0 + clock.warmup_chunk_dt);
      record_series();
      const double rate = (s.collisions_per_particle() - c0) / (s.time() - t0);
      // Next step of about step_cpp collisions per particle; doubled while nothing happens.
      clock.warmup_chunk_dt = rate > 0 ? step_cpp / rate : 2 * clock.warmup_chunk_dt;
      if (rate > 0) clock.rate_estimate = rate;
      progress.update(run.warmup_auto ? "warmup (auto)" : "warmup", s.collisions_per_particle(),
                      target, s.counters().collisions());
      if (run.warmup_auto && s.collisions_per_particle() >= run.steady_window &&
          clock.series_points % kSteadyCheckEvery == 0) {
        if (const auto since = series.steady_since(run.steady_window)) {
          clock.steady = true;
          clock.steady_since = *since;
          break;
        }
      }
      maybe_checkpoint();
    }
    if (!(clock.rate_estimate > 0)) {
      s.snapshot(snap);
      double sum2 = 0, mx = 0;
      for (double v : snap.vx) mx += v;
      mx /= double(snap.vx.size());
      for (std::size_t i = 0; i < snap.vx.size(); ++i)
        sum2 += (snap.vx[i] - mx) * (snap.vx[i] - mx) + snap.vy[i] * snap.vy[i];
      clock.rate_estimate = enskog_rate(scene, sum2 / (2.0 * double(snap.vx.size())));
    }
    // One sample per 2.5 collisions per particle: consecutive samples are then nearly
    // independent. The statistics then add ~60 % to the engine's time in the paper's dense
    // channel (~180 us per sample at N = 900, most of it the pair correlations), ~10 % in the
    // dilute one.
    clock.sample_every = run.sample_every > 0 ? run.sample_every : 2.5 / clock.rate_estimate;
    clock.warmup_end_cpp = clock.sampling_origin_cpp = s.collisions_per_particle();
    clock.warmup_end_time = clock.sampling_begin = s.time();
    stats.begin(s.time());
    summary.begin_sampling(s.time());
    clock.phase = 1;
  }

  void sample(Progress& progress) {
    Simulation& s = *sim;
    s.set_observer(&fanout);
    const double target = clock.sampling_origin_cpp + scene.run.sample;
    std::uint64_t idle = 0;
    while (s.collisions_per_particle() < target) {
      const std::uint64_t before = s.counters().collisions();
      ++clock.samples;
      advance_to(clock.sampling_begin + double(clock.samples) * clock.sample_every);
      s.snapshot(snap);
      stats.sample(snap);
      summary.sample(snap);
      if (clock.samples % kSamplesPerSeriesPoint == 0) record_series();
      progress.update("sample", s.collisions_per_particle() - clock.sampling_origin_cpp,
                      scene.run.sample, s.counters().collisions());
      idle = s.counters().collisions() == before ? idle + 1 : 0;
      if (idle >= 1000000)
        throw std::runtime_error(fmt::format(
            "no collision in the last {} sampling intervals (t = {:.6g}); the run cannot reach "
            "its target",
            idle, s.time()));
      maybe_checkpoint();
    }
    s.set_observer(nullptr);
    summary.end_sampling(s.time());
    summary.end_run(s.kinetic_energy());
    clock.phase = 2;
  }

  std::vector<Observable> run_observables() const {
    const auto scalar = [](std::string path, double v, std::string unit, std::string what) {
      return Observable{std::move(path), {}, {v}, std::move(unit), std::move(what)};
    };
    const std::string t_unit = scene.engine.gravity > 0 ? "sqrt(d/g)" : "d/sqrt(T0)";
    return {
        scalar("run/steady_state_reached", clock.steady ? 1 : 0, "1",
               scene.run.warmup_auto
                   ? "1 if flow rate and kinetic energy were flat within their noise before "
                     "sampling began (warmup = auto), 0 if warmup_max came first"
                   : "warm-up of a fixed length: not tested (always 0)"),
        scalar("run/steady_since", clock.steady ? clock.steady_since : NAN, t_unit,
               "time from which the flow was steady (NaN if not detected)"),
        scalar("run/warmup_collisions_per_particle", clock.warmup_end_cpp, "1",
               "collisions per particle when sampling began"),
        scalar("run/warmup_time", clock.warmup_end_time, t_unit, "time when sampling began"),
        scalar("run/sample_every", clock.sample_every, t_unit, "time between samples"),
        scalar("run/samples", double(clock.samples), "1", "samples taken"),
    };
  }

  void write_run_file() {
    const auto path = out / "run.h5";
    H5mdHeader header;
    const char* user = std::getenv("USER");
    header.author = user && *user ? user : "unknown";
    header.creator_version = GPF_VERSION;
    header.scales = run_scales(scene.engine);
    header.length = scene.engine.length;
    header.width = scene.engine.width;
    header.boundary_y = scene.engine.boundary_y;
    H5mdWriter w(path, header);
    if (trajectory) {
      std::fflush(trajectory);
      std::ifstream in(trajectory_path(), std::ios::binary);
      const std::size_t n = std::size_t(scene.engine.particles);
      Snapshot frame;
      frame.length = scene.engine.length;
      frame.width = scene.engine.width;
      for (auto* v : {&frame.x, &frame.y, &frame.vx, &frame.vy}) v->resize(n);
      for (std::uint64_t k = 0; k < clock.frames; ++k) {
        std::int64_t step = 0;
        in.read(reinterpret_cast<char*>(&step), sizeof step);
        in.read(reinterpret_cast<char*>(&frame.time), sizeof(double));
        for (auto* v : {&frame.x, &frame.y, &frame.vx, &frame.vy})
          in.read(reinterpret_cast<char*>(v->data()), std::streamsize(n * sizeof(double)));
        if (!in)
          throw std::runtime_error(
              fmt::format("{}: trajectory frame {} is missing", trajectory_path().string(), k));
        w.append_frame(step, frame.time, frame);
      }
    }
    // Time series as H5MD observables /observables/<name>/{step,time,value}.
    const std::vector<Observable> series_data = series.results();
    const std::vector<double>& times = series.time();
    for (const Observable& o : series_data) {
      const std::string name = o.path.substr(o.path.find('/') + 1);
      if (name == "time") continue;
      w.describe_observable(name, o.unit, o.description);
      for (std::size_t i = 0; i < o.values.size(); ++i)
        w.append_observable(name, std::int64_t(i), times[i], o.values[i]);
    }
    std::vector<Observable> results = stats.results();
    for (Observable& o : run_observables()) results.push_back(std::move(o));
    w.write(results);
    std::string scene_text = scene.text;
    for (const auto& o : scene.overrides) scene_text += "\n# --set " + o;
    w.write_parameters(scene_text, command_line, scene.engine.seed, GPF_VERSION);
    w.close();
  }
};

RunJob::RunJob(const Scene& scene, std::filesystem::path out_dir, std::string command_line)
    : s_(std::make_unique<State>(scene, std::move(out_dir), std::move(command_line))) {
  s_->sim.emplace(scene.engine);
  s_->summary.start_run(s_->sim->kinetic_energy());
  s_->open_renderer(false);
  s_->open_trajectory(false);
  // A new run into a folder used before: an old movie would not show this run.
  std::error_code ignored;
  std::filesystem::remove(s_->out / "movie.mp4", ignored);
}

RunJob::RunJob(std::unique_ptr<State> state) : s_(std::move(state)) {}
RunJob::~RunJob() = default;

const Scene& RunJob::scene() const {
  return s_->scene;
}

namespace {

// Opens out_dir's checkpoint, reads its header and the scene stored in it, and hands them to
// body; every failure becomes one error naming the checkpoint file and `doing`.
template <class Body>
auto with_checkpoint(const std::filesystem::path& out_dir, const char* doing, Body body) {
  const auto path = out_dir / kCheckpointName;
  std::ifstream file(path, std::ios::binary);
  if (!file)
    throw std::runtime_error(fmt::format("{}: no checkpoint to resume from", path.string()));
  std::string bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  try {
    if (bytes.size() < kTrailerBytes ||
        bytes.compare(bytes.size() - kTrailerBytes, 8, kChecksumTag, 8) != 0)
      throw std::runtime_error("truncated, or written by another version of gpf");
    std::uint64_t sum = 0;
    std::memcpy(&sum, bytes.data() + bytes.size() - sizeof sum, sizeof sum);
    bytes.resize(bytes.size() - kTrailerBytes);
    if (fnv1a(bytes.data(), bytes.size()) != sum)
      throw std::runtime_error("the file is damaged (checksum mismatch)");
    std::istringstream in(std::move(bytes));
    ArchiveReader r(in);
    const CheckpointHeader h = read_checkpoint_header(r);
    // The scene as it was when the run started, not as the file may read now.
    const Scene scene = parse_scene(h.text, h.scene_path, h.overrides);
    return body(in, r, h, scene);
  } catch (const SceneError& e) {
    throw std::runtime_error(
        fmt::format("{}: the stored scene no longer parses: {}", path.string(), e.what()));
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(fmt::format("{}: {}: {}", path.string(), doing, e.what()));
  }
}

}  // namespace

std::unique_ptr<RunJob> RunJob::resume(const std::filesystem::path& out_dir,
                                       const std::string& gl) {
  return with_checkpoint(
      out_dir, "cannot resume",
      [&](std::istream& in, ArchiveReader& r, const CheckpointHeader& h, const Scene& scene) {
        auto state = std::make_unique<State>(scene, out_dir, h.command_line);
        r.get(state->clock);
        state->sim.emplace(Simulation::load(in));
        state->stats.load(in);
        state->series.load(in);
        state->summary.load(in);
        if (!gl.empty()) state->scene.render.gl = parse_choice<GlBackend>(gl);
        state->open_renderer(true);
        if (state->renderer) state->renderer->load(r);
        r.expect("GPFCKEND");
        state->open_trajectory(true);
        return std::unique_ptr<RunJob>(new RunJob(std::move(state)));
      });
}

Scene RunJob::checkpoint_scene(const std::filesystem::path& out_dir) {
  return with_checkpoint(out_dir, "cannot read",
                         [](std::istream&, ArchiveReader&, const CheckpointHeader&,
                            const Scene& scene) { return scene; });
}

void RunJob::run(Progress& progress, bool quiet) {
  State& s = *s_;
  if (s.clock.phase == 0) s.warmup(progress);
  if (s.clock.phase == 1) s.sample(progress);
  progress.finish();
  s.clock.wall_seconds += seconds_since(s.session_start);
  s.session_start = Clock::now();
  s.write_run_file();
  if (s.renderer) s.renderer->write_spacetime(s.spacetime_path());
  if (s.sink) s.sink->finish();
  const render::FrameSinkReport frames = s.sink ? s.sink->report() : render::FrameSinkReport{};
  const bool movie = s.scene.movie.enabled && s.renderer && s.clock.render_frames > 0;

  const Simulation& sim = *s.sim;
  const RunSummaryResult r = s.summary.result();
  const EngineConfig& e = s.scene.engine;
  const auto opt = [](const std::optional<double>& v) { return v ? Json(*v) : Json(nullptr); };
  const auto finite = [](double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); };
  Json j;
  j["name"] = s.scene.name;
  j["version"] = GPF_VERSION;
  j["units"] =
      "engine units: d = m = 1, g as given; time in sqrt(d/g) (with gravity off, velocities in "
      "sqrt(T0/m))";
  j["seed"] = e.seed;
  j["particles"] = e.particles;
  j["length"] = e.length;
  j["width"] = e.width;
  j["area_fraction"] = s.scene.area_fraction;
  j["collisions"] = sim.counters().collisions();
  j["pair_collisions"] = sim.counters().pair_collisions;
  j["wall_collisions"] = sim.counters().wall_collisions;
  j["collisions_per_particle"] = sim.collisions_per_particle();
  j["time"] = sim.time();
  j["wall_seconds"] = s.clock.wall_seconds;
  j["collisions_per_second"] =
      s.clock.wall_seconds > 0 ? Json(double(sim.counters().collisions()) / s.clock.wall_seconds)
                               : Json(nullptr);
  j["temperature"] = opt(r.temperature);
  j["temperature_definition"] =
      "time average of sum |v - V(t)|^2 / (2 N), V(t) the instantaneous mean velocity of all "
      "disks (bin-wise profiles are in run.h5)";
  j["pressure"] = opt(r.pressure);
  j["pressure_Z"] = opt(r.pressure_Z);
  j["collision_rate"] = opt(r.collision_rate);
  j["tc_fraction"] = opt(r.tc_fraction);
  j["energy_drift"] = opt(r.energy_drift);
  j["wall_momentum_rate"] = opt(r.wall_momentum_rate);
  j["wall_momentum_ratio"] = opt(r.wall_momentum_ratio);
  j["mean_velocity_x"] = opt(r.mean_velocity_x);
  j["pair_loss_rate"] = opt(r.pair_loss_rate);
  j["wall_loss_rate"] = opt(r.wall_loss_rate);
  j["energy_balance_ratio"] = opt(r.energy_balance_ratio);
  // Headline scalars of the bin-wise statistics (their definitions: docs/file-format.md).
  for (const Observable& o : s.stats.results())
    if (o.shape.empty() && o.path.find('/') == std::string::npos) j[o.path] = finite(o.values[0]);
  j["steady_state"] = {
      {"warmup", s.scene.run.warmup_auto ? Json("auto") : Json(s.scene.run.warmup)},
      {"reached", s.scene.run.warmup_auto ? Json(s.clock.steady) : Json(nullptr)},
      {"since_time", s.clock.steady ? Json(s.clock.steady_since) : Json(nullptr)},
      {"warmup_collisions_per_particle", s.clock.warmup_end_cpp},
      {"note", s.scene.run.warmup_auto && !s.clock.steady
                   ? "NOT steady: warmup_max was reached before the flow rate and kinetic "
                     "energy were flat; the statistics describe a flow still developing"
                   : ""}};
  j["sampling"] = {{"samples", s.clock.samples},
                   {"time", r.sampling_time},
                   {"sample_every", s.clock.sample_every},
                   {"sample_every_automatic", s.scene.run.sample_every == 0},
                   {"collision_rate_estimate", s.clock.rate_estimate},
                   {"collision_rate_estimate_method",
                    "measured over the last warm-up step (Enskog if the warm-up was empty)"},
                   {"pair_collisions", r.pair_collisions},
                   {"wall_collisions", r.wall_collisions},
                   {"tc_elastic", r.tc_elastic}};
  j["files"] = {{"run", "run.h5"},
                {"trajectory_frames", s.clock.frames},
                {"rendered_frames", s.clock.render_frames},
                {"spacetime", s.renderer && s.renderer->has_spacetime() && s.clock.render_frames > 0
                                  ? Json("spacetime.png")
                                  : Json(nullptr)},
                {"movie", movie ? Json("movie.mp4") : Json(nullptr)}};
  j["scene"] = schema::scene_json(s.scene);
  const auto summary_path = s.out / "summary.json";
  write_file_atomically(summary_path, j.dump(2) + "\n");

  std::error_code ec;
  std::filesystem::remove(s.checkpoint_path(), ec);
  if (s.trajectory) {
    std::fclose(s.trajectory);
    s.trajectory = nullptr;
    std::filesystem::remove(s.trajectory_path(), ec);
  }
  if (!quiet) {
    fmt::print("gpf: {}: {:.6g} collisions per particle in {:.3g} s ({:.3g} collisions/s)\n",
               s.scene.name, sim.collisions_per_particle(), s.clock.wall_seconds,
               s.clock.wall_seconds > 0 ? double(sim.counters().collisions()) / s.clock.wall_seconds
                                        : 0.0);
    if (movie)
      fmt::print(
          "gpf: {}: {} frames at {} fps ({:.3g} s of movie); this session encoded {} frames in "
          "{:.3g} s of its encoder thread{}, joined {} part(s) in {:.2g} s\n",
          s.sink->movie_path().string(), frames.movie_frames, s.scene.movie.fps,
          double(frames.movie_frames) / s.scene.movie.fps, frames.frames, frames.encode_seconds,
          s.scene.render.frames ? fmt::format(" (PNG: {:.3g} s)", frames.png_seconds) : "",
          frames.parts, frames.join_seconds);
    if (s.scene.run.warmup_auto)
      fmt::print("gpf: {}\n",
                 s.clock.steady ? fmt::format("steady state from t = {:.6g}", s.clock.steady_since)
                                : std::string("NOT steady: warmup_max reached first"));
    const auto value = [&](const char* key) {
      return j.contains(key) && j[key].is_number() ? j[key].get<double>() : NAN;
    };
    if (e.gravity > 0)
      fmt::print(
          "gpf: momentum balance {:.4f} +- {:.4f}, energy balance {:.4f} +- {:.4f} (1 in "
          "steady state)\n",
          value("momentum_balance"), value("momentum_balance_err"), value("energy_balance"),
          value("energy_balance_err"));
    fmt::print("gpf: wrote {}\ngpf: wrote {}\n", (s.out / "run.h5").string(),
               summary_path.string());
  }
}

}  // namespace gpf
