#include "run/run_job.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <vector>

#include "common/build_info.hpp"
#include "common/channel_bins.hpp"
#include "common/hard_disks.hpp"
#include "common/units.hpp"
#include "engine/archive.hpp"
#include "engine/simulation.hpp"
#include "io/atomic_file.hpp"
#include "io/checkpoint_file.hpp"
#include "io/run_folder.hpp"
#include "io/trajectory_spool.hpp"
#include "render/frame/frame_renderer.hpp"
#include "render/output/frame_sink.hpp"
#include "run/frame_session.hpp"
#include "run/progress.hpp"
#include "run/run_estimate.hpp"
#include "run/run_file.hpp"
#include "run/run_report.hpp"
#include "run/run_schedule.hpp"
#include "run/sampling_stops.hpp"
#include "run/stall_watch.hpp"
#include "run/stop_signal.hpp"
#include "run/wave_output.hpp"
#include "run/wave_pictures.hpp"
#include "stats/channel_statistics.hpp"
#include "stats/run_summary.hpp"
#include "stats/time_series.hpp"
#include "stats/wave_field.hpp"

namespace gpf {
namespace {

using Clock = std::chrono::steady_clock;

constexpr char kCheckpointName[] = "checkpoint.gpf";
constexpr char kTrajectoryName[] = "trajectory.partial";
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

// Enskog collision frequency per particle, 2 sqrt(pi) n d g0 sqrt(T/m), Henderson's g0: the
// first guess of the warm-up step before any rate is measured.
double enskog_rate(const Scene& scene, double temperature) {
  const double nu = scene.area_fraction;
  const double n = scene.engine.particles / (scene.engine.length * scene.engine.width);
  return 2 * std::sqrt(std::numbers::pi) * n * henderson_g0(nu) * std::sqrt(temperature);
}

// Whether a band's transits can be counted: its verdict is a travelling wave
// (docs/model.md#density-waves) that moves relative to the mean flow by more than its errors.
bool travelling_wave(const WaveAnalysis& a) {
  if (a.wave_class != WaveClass::travelling) return false;
  const double err = std::hypot(a.phase_speed_err, a.mean_flow_err);
  return std::fabs(a.phase_speed - a.mean_flow) > 3 * err;
}

// What a run of the scene writes into its folder, for the folder's manifest.
RunOutputs run_outputs(const Scene& scene) {
  RunOutputs o;
  const bool frames = scene.render.every > 0;
  o.checkpoints = scene.output.checkpoint_every > 0;
  o.trajectory = scene.output.trajectory_every > 0;
  o.frames = frames && scene.render.frames;
  o.movie = frames && scene.movie.enabled;
  o.spacetime = (frames && scene.render.spacetime) || scene.waves.enabled;
  return o;
}

}  // namespace

struct RunJob::State {
  // First, so that it goes last: the folder stays locked until everything else is closed.
  std::unique_ptr<RunFolder> folder;
  Scene scene;
  std::filesystem::path out;
  std::string command_line;
  std::optional<Simulation> sim;
  ChannelStatistics stats;
  TimeSeries series;
  RunSummary summary;
  RunClock clock;
  std::unique_ptr<TrajectorySpool> trajectory;  // frames as they come, into run.h5 at the end
  std::unique_ptr<FrameSession> renderer;       // with [render] every > 0
  std::unique_ptr<render::FrameSink> sink;      // PNG files and movie of its frames
  std::unique_ptr<WaveField> waves;             // with [waves], from the start of sampling
  std::vector<DiskState> wave_disks;            // scratch of sample_waves
  Snapshot snap;
  RunSchedule schedule;  // the stops of the current phase (build_schedule)
  std::optional<SamplingStops> sampling;
  Progress* progress = nullptr;  // of the current phase, for the pauses
  const char* phase_label = "";
  Clock::time_point session_start = Clock::now(), last_checkpoint = Clock::now();
  double disk_limit = std::numeric_limits<double>::infinity();  // bytes this run may write
  std::optional<StallWatch> watch;   // looks at the progress between budgets of events
  bool finished_checkpoint = false;  // this session checkpointed the finished sampling

  State(const Scene& sc, std::filesystem::path dir, std::string cmd)
      : scene(sc),
        out(std::move(dir)),
        command_line(std::move(cmd)),
        stats(sc.stats, sc.engine),
        series(sc.engine, sc.waves.enabled),
        summary(sc.engine) {}

  std::filesystem::path checkpoint_path() const { return out / kCheckpointName; }
  std::filesystem::path spacetime_path() const { return out / "spacetime.png"; }

  void open_trajectory(bool resuming) {
    if (!(scene.output.trajectory_every > 0)) return;
    const auto path = out / kTrajectoryName;
    const auto n = std::size_t(scene.engine.particles);
    trajectory = resuming ? std::make_unique<TrajectorySpool>(path, n, clock.trajectory_bytes,
                                                              clock.trajectory_hash)
                          : std::make_unique<TrajectorySpool>(path, n);
  }

  // What the run has written (the trajectory exactly, frames as estimated) plus `more` must stay
  // within output.max_disk_gb: the estimate before the run can be off, this bound cannot.
  void check_disk(double more) const {
    // The trajectory twice: its spool and its copy in run.h5, until run.h5 is complete.
    const double written = 2 * double(clock.trajectory_bytes) +
                           double(clock.render_frames) * rendered_frame_bytes(scene);
    if (written + more > disk_limit)
      throw std::runtime_error(fmt::format(
          "{}: the run's output would exceed output.max_disk_gb ({:.3g} GB) with its next frame "
          "(it counts {:.3g} GB so far: the trajectory twice, for its spool and its copy in "
          "run.h5); it stops here: store fewer frames (output.trajectory_every, render.every)",
          out.string(), disk_limit / 1e9, written / 1e9));
  }

  // The bound for the rest of the run: what it may still write, plus what it wrote so far.
  void set_disk_limit(const RunLimits& limits) {
    disk_limit = limits.disk_bytes + 2 * double(clock.trajectory_bytes) +
                 double(clock.render_frames) * rendered_frame_bytes(scene);
  }

  void write_frame() {
    check_disk(2 * trajectory_frame_bytes(scene.engine.particles));
    sim->snapshot(snap);
    // The image counts unwrap the positions: between two frames a fast disk may cross the box
    // several times, which no minimum-image difference of the positions can tell.
    std::vector<std::int32_t> image_x, image_y;
    sim->images(image_x, image_y);
    trajectory->append(std::int64_t(sim->counters().collisions()), snap, image_x, image_y);
    clock.trajectory_bytes = trajectory->bytes();
    clock.trajectory_hash = trajectory->hash();
  }

  // Opens the font and the GL context before the first collision, so that a machine that
  // cannot draw fails at once rather than after hours of simulation.
  void open_renderer() {
    const RenderSettings& r = scene.render;
    if (!(r.every > 0)) return;
    renderer = std::make_unique<FrameSession>(scene);
    if (clock.render_range_fixed) renderer->renderer().fix_range(clock.render_lo, clock.render_hi);
  }

  // A resumed run continues the frames the checkpoint counts: they must all be there.
  void check_frames_on_disk() const {
    if (!renderer || !scene.render.frames) return;
    for (std::uint64_t k = 0; k < clock.render_frames; ++k) {
      const auto png = out / "frames" / fmt::format("frame_{:06d}.png", k);
      std::error_code ec;
      if (!std::filesystem::is_regular_file(std::filesystem::symlink_status(png, ec)))
        throw std::runtime_error(fmt::format(
            "{} is missing (the checkpoint counts {} frames drawn); the frames on disk are not "
            "the checkpoint's, so the run cannot be resumed",
            png.string(), clock.render_frames));
    }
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
    check_disk(rendered_frame_bytes(scene));
    sim->snapshot(snap);
    const render::Image& image = renderer->draw(snap, sim->collisions_per_particle());
    folder->cover_frames(clock.render_frames + 1);  // listed before the file is written
    sink->add(image, clock.render_frames);
    clock.render_range_fixed = true;
    clock.render_lo = renderer->renderer().range_lo();
    clock.render_hi = renderer->renderer().range_hi();
  }

  void open_waves() {
    waves = std::make_unique<WaveField>(wave_field_config(
        scene, {clock.waves_every, clock.waves_frame_velocity}, clock.waves_origin));
  }

  // At the start of sampling: the frame of the columns (the mean flow then, or the lab) and the
  // sampling interval, from the flow as it is then (wave_sampling_interval).
  void begin_waves() {
    sim->snapshot(snap);
    const WaveClock wc = wave_clock(scene, snap, clock.sample_every);
    clock.waves_automatic = scene.waves.every_auto;
    clock.waves_every = wc.every;
    clock.waves_frame_velocity = wc.frame_velocity;
    clock.waves_origin = sim->time();
    clock.waves_samples = 0;
    open_waves();
  }

  // The stops of the phase the run is in: trajectory and rendered frames throughout (frame k
  // at k every), and while sampling the statistics and the wave field. Rebuilt at each phase and
  // after a resume; the counts they go on from are the clock's.
  void build_schedule() {
    schedule.clear();
    if (trajectory)
      schedule.add("trajectory", 0, scene.output.trajectory_every, 0, clock.frames,
                   [this](double) { write_frame(); });
    if (renderer)
      schedule.add("render", 0, scene.render.every, 0, clock.render_frames,
                   [this](double) { render_frame(); });
    if (clock.phase != 1) return;
    sampling.emplace(*sim, stats, summary, waves.get());
    const SamplingClock c{clock.sampling_begin, clock.sample_every, &clock.samples,
                          clock.waves_origin,   clock.waves_every,  &clock.waves_samples};
    sampling->add_to(schedule, c, [this](const Snapshot& s) {
      // The schedule counts this sample once it returns.
      if ((clock.samples + 1) % kSamplesPerSeriesPoint == 0) record_series(s);
    });
  }

  // Between budgets of events and after stops: the stall watch, the progress line, signals and
  // the periodic checkpoint. None of them touches the engine's state.
  void pause() {
    watch->look(*sim);
    if (progress) show_progress();
    maybe_checkpoint();
  }

  void show_progress() {
    const double cpp = sim->collisions_per_particle();
    if (clock.phase == 0) {
      const RunSettings& run = scene.run;
      progress->update(phase_label, cpp, run.warmup_auto ? run.warmup_max : run.warmup,
                       sim->counters().collisions());
    } else {
      progress->update(phase_label, cpp - clock.sampling_origin_cpp, scene.run.sample,
                       sim->counters().collisions());
    }
  }

  // Collision units (Simulation::collision_units_done) of a count in collisions per particle.
  std::uint64_t units_of(double collisions_per_particle) const {
    return std::uint64_t(std::ceil(collisions_per_particle * double(scene.engine.particles)));
  }

  void record_series() {
    sim->snapshot(snap);
    record_series(snap);
  }
  void record_series(const Snapshot& now) {
    series.sample(now, sim->counters());
    ++clock.series_points;
  }

  void save_checkpoint() {
    // The frames counted in the checkpoint must be on disk (and the movie's part closed) first.
    if (sink) sink->checkpoint();
    if (trajectory) trajectory->sync();
    clock.wall_seconds += seconds_since(session_start);
    session_start = Clock::now();
    const CheckpointHeader header{scene.text, scene.path.string(), command_line, folder->run_id(),
                                  scene.overrides};
    write_checkpoint(checkpoint_path(), header, [&](std::ostream& bytes, ArchiveWriter& w) {
      w.put(clock);
      sim->save(bytes);
      stats.save(bytes);
      series.save(bytes);
      summary.save(bytes);
      if (waves) waves->save(bytes);
      if (renderer) renderer->save(w);
    });
    last_checkpoint = Clock::now();
    // The diagram so far, so that a long run shows its waves before it ends.
    if (renderer) renderer->write_spacetime(spacetime_path());
  }

  // After every warm-up step and every sample: the periodic checkpoint, or on a stop signal a
  // checkpoint now (also with checkpoint_every = 0) and RunStopped. Both are taken at the same
  // place in the loop, so a stopped run resumes exactly like a killed one.
  void maybe_checkpoint() {
    if (const int signal = stop_signal()) {
      save_checkpoint();
      throw RunStopped(signal, stopped_text(signal));
    }
    const double every = scene.output.checkpoint_every;
    if (every > 0 && seconds_since(last_checkpoint) >= every) save_checkpoint();
  }

  std::string stopped_text(int signal) const {
    const double cpp = sim->collisions_per_particle();
    std::string where;
    if (clock.phase == 0) {
      const double target = scene.run.warmup_auto ? scene.run.warmup_max : scene.run.warmup;
      where =
          fmt::format("in the warm-up at {:.6g} of {:.6g} collisions per particle", cpp, target);
    } else {
      where = fmt::format("while sampling at {:.6g} of {:.6g} collisions per particle ({:.0f}%)",
                          cpp - clock.sampling_origin_cpp, scene.run.sample,
                          100 * (cpp - clock.sampling_origin_cpp) / scene.run.sample);
    }
    return fmt::format(
        "stopped by {} {}; checkpoint written to {}; continue with: gpf run --resume {}",
        stop_signal_name(signal), where, checkpoint_path().string(), out.string());
  }

  // The balances of the samples so far, for the progress lines of batch logs: the momentum the
  // walls take and the energy gravity feeds in, each over what they should balance (1 when
  // steady; "momentum_balance" and "energy_balance" of summary.json).
  std::string balances_so_far() const {
    if (!(scene.engine.gravity > 0)) return {};
    RunSummary now = summary;
    now.end_sampling(sim->time());
    const RunSummaryResult r = now.result();
    if (!r.wall_momentum_ratio || !r.energy_balance_ratio || !(*r.energy_balance_ratio > 0))
      return {};
    return fmt::format("momentum balance {:.4f}, energy balance {:.4f}", *r.wall_momentum_ratio,
                       1 / *r.energy_balance_ratio);
  }

  void warm_up(Progress& progress_line) {
    const RunSettings& run = scene.run;
    Simulation& s = *sim;
    const double target = run.warmup_auto ? run.warmup_max : run.warmup;
    const std::uint64_t target_units = units_of(target);
    const double step_cpp =
        std::clamp((run.warmup_auto ? run.steady_window : run.warmup) / 200, 0.5, kWarmupStepMax);
    if (clock.warmup_chunk_dt == 0) {
      clock.warmup_chunk_dt = step_cpp / enskog_rate(scene, scene.engine.temperature);
      record_series();  // the state at t = 0
    }
    progress = &progress_line;
    phase_label = run.warmup_auto ? "warmup (auto)" : "warmup";
    build_schedule();
    watch->mark(s);
    while (clock.warmup_step_open || s.collision_units_done() < target_units) {
      if (!clock.warmup_step_open) {
        clock.warmup_step_open = true;
        clock.warmup_step_t0 = s.time();
        clock.warmup_step_c0 = s.collisions_per_particle();
        clock.warmup_step_end = s.time() + clock.warmup_chunk_dt;
      }
      // The warm-up ends at the collision that reaches its length, wherever the step ends.
      schedule.advance(s, clock.warmup_step_end, target_units, [this] { pause(); });
      clock.warmup_step_open = false;
      watch->look(s);
      record_series();
      const double rate =
          (s.collisions_per_particle() - clock.warmup_step_c0) / (s.time() - clock.warmup_step_t0);
      // Next step of about step_cpp collisions per particle; doubled while nothing happens.
      clock.warmup_chunk_dt = rate > 0 ? step_cpp / rate : 2 * clock.warmup_chunk_dt;
      if (rate > 0) clock.rate_estimate = rate;
      show_progress();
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
    // independent (docs/performance.md says what the statistics cost).
    clock.sample_every = run.sample_every > 0 ? run.sample_every : 2.5 / clock.rate_estimate;
    check_samples_reachable();
    // The output of the sampling, now with the measured collision rate: refused before it
    // begins if it cannot fit (the estimate before the run assumed a rate).
    const RunLimits limits = run_limits(scene, out);
    check_run_fits(scene, estimate_run(scene, clock.rate_estimate, run.sample), limits, false);
    clock.warmup_end_cpp = clock.sampling_origin_cpp = s.collisions_per_particle();
    clock.sampling_origin_units = s.collision_units_done();
    clock.warmup_end_time = clock.sampling_begin = s.time();
    stats.begin(s.time());
    summary.begin_sampling(s.time());
    if (scene.waves.enabled) begin_waves();
    clock.phase = 1;
  }

  // The sampling ends at its collision target, whatever its interval: an interval longer than
  // the sampling would end it with one sample or none (no mean, no error), so it is refused
  // before sampling begins.
  void check_samples_reachable() const {
    const double duration = scene.run.sample / clock.rate_estimate;
    constexpr double kFewest = 2;
    if (duration / clock.sample_every >= kFewest) return;
    const bool automatic = !(scene.run.sample_every > 0);
    throw std::runtime_error(fmt::format(
        "{}: run.sample_every = {:.6g} gives about {:.3g} samples in the whole sampling ({:.6g} "
        "collisions per particle take about {:.6g} time units at the measured rate of {:.3g} per "
        "particle and unit time), fewer than {}: {}",
        scene.path.string(), clock.sample_every, duration / clock.sample_every, scene.run.sample,
        duration, clock.rate_estimate, kFewest,
        automatic
            ? "the automatic interval follows the collision rate of the warm-up; warm the "
              "flow up first (run.warmup) or set run.sample_every"
            : fmt::format("choose run.sample_every <= {:.3g}, or \"auto\"", duration / kFewest)));
  }

  // After run.sample: samples on until the whole width's travelling wave has crossed the box
  // scene.waves.transits times relative to the flow, L / |c - U| each, with c and U measured from
  // the field so far (they settle as it grows), or until transits_max_factor times the time
  // run.sample took. Deterministic in the run's state: the analysis reads the field, and the
  // field is the same whatever else is recorded.
  void sample_transits() {
    Simulation& s = *sim;
    const double L = scene.engine.length;
    const double took = s.time() - clock.sampling_begin;
    const double cap = clock.sampling_begin + scene.waves.transits_max_factor * took;
    for (;;) {
      std::optional<WaveAnalysis> a;
      try {
        a = analyse_band(wave_bands(*waves, {clock.waves_every, clock.waves_automatic})[0]);
      } catch (const std::invalid_argument&) {
        // Too few rows to analyse yet: sample on.
      }
      if (a && !travelling_wave(*a)) {
        clock.transits_state = transits_no_wave;
        clock.transits_measured = NAN;
        return;
      }
      const double relative = a ? std::fabs(a->phase_speed - a->mean_flow) : 0;
      clock.transits_speed = relative;
      clock.transits_measured = (s.time() - clock.sampling_begin) * relative / L;
      if (a && clock.transits_measured >= scene.waves.transits) {
        clock.transits_state = transits_reached;
        return;
      }
      if (s.time() >= cap) {
        clock.transits_state = transits_cut;
        return;
      }
      // To the time the current speeds ask for, a little beyond; a tenth of the cap's stretch at
      // most at once, so that the speeds are measured again as the field grows.
      const double need =
          relative > 0 ? clock.sampling_begin + 1.02 * scene.waves.transits * L / relative : cap;
      const double until = std::min({cap, need, s.time() + 0.1 * (cap - clock.sampling_begin)});
      schedule.advance(s, std::max(until, s.time()), UINT64_MAX, [this] { pause(); });
    }
  }

  void sample(Progress& progress_line) {
    Simulation& s = *sim;
    progress = &progress_line;
    phase_label = "sample";
    progress_line.set_detail([this] { return balances_so_far(); });
    build_schedule();
    sampling->observe();
    watch->mark(s);
    // The run ends at the collision that reaches its target, whatever its stops, or later when
    // [waves] transits asks for more of the pattern's own clock.
    schedule.advance(s, RunSchedule::kForever,
                     clock.sampling_origin_units + units_of(scene.run.sample), [this] { pause(); });
    if (waves && scene.waves.transits > 0) sample_transits();
    progress_line.set_detail({});
    progress = nullptr;
    sampling->stop_observing();
    summary.end_sampling(s.time());
    summary.end_run(s.kinetic_energy());
    clock.phase = 2;
  }

  std::vector<Observable> run_observables() const {
    const auto scalar = [](std::string path, double v, std::string unit, std::string what) {
      return Observable{std::move(path), {}, {v}, std::move(unit), std::move(what)};
    };
    const std::string t_unit = unit_names(scene.engine.gravity > 0).time;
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
        scalar("run/sampling_time", sim->time() - clock.sampling_begin, t_unit,
               "simulated time of the sampling"),
        scalar("waves/transits", scene.waves.transits > 0 ? clock.transits_measured : NAN, "1",
               "transits of the box relative to the flow that the sampling covered, sampling "
               "time |c - U| / L of the whole width's wave (NaN: not asked, or no travelling "
               "wave)"),
        scalar("waves/transits_reached", clock.transits_state == transits_reached ? 1 : 0, "1",
               "1 if the sampling covered waves.transits transits; 0 if not asked, cut by "
               "waves.transits_max_factor, or the whole width has no travelling wave"),
    };
  }

  void finish(bool quiet) {
    // The finished sampling checkpointed before anything is written: a disk that fills while
    // run.h5 is written leaves this for --resume, which then only writes the outputs again.
    if (scene.output.checkpoint_every > 0 && !finished_checkpoint) {
      save_checkpoint();
      finished_checkpoint = true;
    }
    progress_wall();
    std::vector<Observable> results = stats.results();
    for (Observable& o : run_observables()) results.push_back(std::move(o));
    std::vector<WaveBandRecord> wave_records;
    std::optional<WaveAnalysis> whole_width;  // band 0's analysis, for DIR/spacetime.png
    nlohmann::ordered_json wave_summary;
    if (waves) {
      wave_records = wave_bands(*waves, {clock.waves_every, clock.waves_automatic});
      wave_summary = analyse_waves_of_run(wave_records, results, whole_width);
    }
    write_run_file(out / "run.h5", {scene, command_line, trajectory.get(), clock.frames, series,
                                    results, [&](H5mdWriter& w) {
                                      if (!wave_records.empty()) write_wave_field(w, wave_records);
                                    }});
    if (renderer) renderer->write_spacetime(spacetime_path());
    // With [waves], the diagram comes from the field: sampled so that nothing aliases, where the
    // frames' diagram is taken only as often as frames are drawn.
    bool wave_spacetime = false;
    if (whole_width) try {
        write_wave_spacetime(wave_records[0], *whole_width, spacetime_path(), scene);
        wave_spacetime = true;
      } catch (const std::exception& e) {
        fmt::print(stderr, "gpf: note: {} was not drawn from the density-wave field: {}\n",
                   spacetime_path().string(), e.what());
      }
    if (sink) sink->finish();
    const render::FrameSinkReport frames = sink ? sink->report() : render::FrameSinkReport{};
    const bool movie = scene.movie.enabled && renderer && clock.render_frames > 0;

    RunOutcome outcome(scene, clock);
    outcome.counters = sim->counters();
    outcome.collisions_per_particle = sim->collisions_per_particle();
    outcome.time = sim->time();
    outcome.summary = summary.result();
    const std::string bound_suffix = "_lower_bound";
    for (const Observable& o : results) {
      if (o.shape.empty() && o.path.find('/') == std::string::npos) outcome.headline.push_back(o);
      if (o.path.ends_with("_err" + bound_suffix) &&
          std::any_of(o.values.begin(), o.values.end(), [](double v) { return v > 0; }))
        outcome.lower_bound_errors.push_back(o.path.substr(0, o.path.size() - bound_suffix.size()));
    }
    outcome.spacetime =
        wave_spacetime || (renderer && renderer->has_spacetime() && clock.render_frames > 0);
    outcome.movie = movie;
    outcome.waves = wave_summary;
    if (movie)
      outcome.movie_line = fmt::format(
          "{}: {} frames at {} fps ({:.3g} s of movie); this session encoded {} frames in "
          "{:.3g} s of its encoder thread{}, joined {} part(s) in {:.2g} s",
          sink->movie_path().string(), frames.movie_frames, scene.movie.fps,
          double(frames.movie_frames) / scene.movie.fps, frames.frames, frames.encode_seconds,
          scene.render.frames ? fmt::format(" (PNG: {:.3g} s)", frames.png_seconds) : "",
          frames.parts, frames.join_seconds);
    const auto summary_file = summary_json(outcome, std::string(gpf_version()));
    write_file_atomically(out / "summary.json", summary_file.dump(2) + "\n");

    std::error_code ec;
    std::filesystem::remove(checkpoint_path(), ec);
    if (trajectory) trajectory->remove();
    trajectory.reset();
    folder->finish(clock.render_frames);
    if (!quiet) print_report(outcome, summary_file, out);
    // Said even with --quiet: it changes what the numbers mean.
    const BalanceCheck balances = balance_check(outcome);
    if (balances.steady == false)
      fmt::print(stderr, "gpf: warning: {}: {}\n", scene.name, balances.text);
  }

  // Each band's analysis into results (under waves/band_<b>/analysis) and into the summary; a
  // band that cannot be analysed (too few samples) says why instead.
  nlohmann::ordered_json analyse_waves_of_run(const std::vector<WaveBandRecord>& bands,
                                              std::vector<Observable>& results,
                                              std::optional<WaveAnalysis>& whole_width) const {
    nlohmann::ordered_json out = nlohmann::ordered_json::array();
    for (std::size_t b = 0; b < bands.size(); ++b) {
      try {
        const WaveAnalysis a = analyse_band(bands[b]);
        for (Observable& o : wave_observables(a, fmt::format("waves/band_{}/analysis", b)))
          results.push_back(std::move(o));
        out.push_back(wave_json(a, bands[b].bin_lo, bands[b].bin_hi));
        if (b == 0) whole_width = a;
      } catch (const std::invalid_argument& e) {
        fmt::print(stderr, "gpf: note: the density waves of bins {}-{} were not analysed: {}\n",
                   bands[b].bin_lo, bands[b].bin_hi, e.what());
        out.push_back({{"bins", {bands[b].bin_lo, bands[b].bin_hi}}, {"error", e.what()}});
      }
    }
    return out;
  }

  void progress_wall() {
    clock.wall_seconds += seconds_since(session_start);
    session_start = Clock::now();
  }
};

RunJob::RunJob(const Scene& scene, std::filesystem::path out_dir, std::string command_line,
               bool replace)
    // The bounds are checked before the State allocates the statistics and the engine.
    : s_((check_run_fits(scene, estimate_run(scene), run_limits(scene, out_dir)),
          std::make_unique<State>(scene, std::move(out_dir), std::move(command_line)))) {
  State& s = *s_;
  // The folder is locked and checked before anything is built, and changed (the old run's files
  // removed, this run's manifest written) only once the engine and the renderer stand: a scene
  // the engine refuses, or a machine that cannot draw, leaves it as it was.
  s.folder = std::make_unique<RunFolder>(s.out);
  const RunOutputs outputs = run_outputs(scene);
  s.folder->check_new_run(outputs, replace);
  const RunLimits limits = run_limits(scene, s.out);
  check_run_fits(scene, estimate_run(scene), limits);
  s.set_disk_limit(limits);
  s.watch.emplace(s.scene, estimate_run(s.scene).rate);
  s.sim.emplace(scene.engine);
  s.summary.start_run(s.sim->kinetic_energy());
  s.open_renderer();
  s.folder->begin_new_run(outputs, replace, scene.name);
  if (s.renderer) s.open_frame_sink(false);
  s.open_trajectory(false);
}

RunJob::RunJob(std::unique_ptr<State> state) : s_(std::move(state)) {}
RunJob::~RunJob() = default;

const Scene& RunJob::scene() const {
  return s_->scene;
}
const RunClock& RunJob::clock() const {
  return s_->clock;
}
const Simulation& RunJob::simulation() const {
  return *s_->sim;
}

namespace {

// Reads out_dir's checkpoint and the scene stored in it, and hands them to body; every failure
// becomes one error naming the checkpoint file and `doing`.
template <class Body>
auto with_checkpoint(const std::filesystem::path& out_dir, const char* doing, Body body) {
  const auto path = out_dir / kCheckpointName;
  try {
    CheckpointReader file(path);
    const CheckpointHeader& h = file.header();
    // The scene as it was when the run started, not as the file may read now.
    const Scene scene = parse_scene(h.scene_text, h.scene_path, h.overrides);
    return body(file, scene);
  } catch (const SceneError& e) {
    throw std::runtime_error(
        fmt::format("{}: the stored scene no longer parses: {}", path.string(), e.what()));
  } catch (const std::runtime_error& e) {
    if (std::string_view(e.what()) == "no checkpoint to resume from")
      throw std::runtime_error(fmt::format("{}: no checkpoint to resume from", path.string()));
    throw std::runtime_error(fmt::format("{}: {}: {}", path.string(), doing, e.what()));
  }
}

}  // namespace

std::unique_ptr<RunJob> RunJob::resume(const std::filesystem::path& out_dir,
                                       const std::string& gl) {
  // Locked before the checkpoint is read: a run still going on in the folder is never resumed.
  auto folder = std::make_unique<RunFolder>(out_dir);
  return with_checkpoint(out_dir, "cannot resume", [&](CheckpointReader& file, const Scene& scene) {
    auto state = std::make_unique<State>(scene, out_dir, file.header().command_line);
    folder->begin_resume(file.header().run_id);
    state->folder = std::move(folder);
    ArchiveReader& r = file.archive();
    r.get(state->clock);
    state->sim.emplace(Simulation::load(file.in()));
    state->stats.load(file.in());
    state->series.load(file.in());
    state->summary.load(file.in());
    if (state->scene.waves.enabled && state->clock.phase >= 1) {
      state->open_waves();
      state->waves->load(file.in());
    }
    if (!gl.empty()) state->scene.render.frame.backend = parse_choice<GlBackend>(gl);
    state->open_renderer();
    if (state->renderer) state->renderer->load(r);
    file.finish();
    // What the checkpoint counts must be on disk as it left it: the trajectory (its length and
    // hash), the PNG frames, the movie's parts (or the frames to encode them again from).
    state->open_trajectory(true);
    state->check_frames_on_disk();
    state->set_disk_limit(run_limits(state->scene, out_dir));
    state->watch.emplace(state->scene, estimate_run(state->scene).rate);
    if (state->renderer) state->open_frame_sink(true);
    return std::unique_ptr<RunJob>(new RunJob(std::move(state)));
  });
}

Scene RunJob::checkpoint_scene(const std::filesystem::path& out_dir) {
  return with_checkpoint(out_dir, "cannot read",
                         [](CheckpointReader&, const Scene& scene) { return scene; });
}

void RunJob::warm_up(Progress& progress) {
  if (s_->clock.phase == 0) s_->warm_up(progress);
}

void RunJob::sample(Progress& progress) {
  if (s_->clock.phase == 1) s_->sample(progress);
}

void RunJob::finish(bool quiet) {
  s_->finish(quiet);
}

void RunJob::run(Progress& progress, bool quiet) {
  warm_up(progress);
  sample(progress);
  progress.finish();
  finish(quiet);
}

void RunJob::save_checkpoint() {
  s_->save_checkpoint();
}

}  // namespace gpf
