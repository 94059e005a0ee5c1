#include "run/run_estimate.hpp"

#include <fmt/format.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <string>

#include "common/hard_disks.hpp"
#include "engine/initial_state.hpp"
#include "stats/wave_field.hpp"

namespace gpf {
namespace {

std::string bytes_text(double b) {
  if (!(b < 1e30)) return fmt::format("{:.2g} GB", b / 1e9);
  if (b >= 1e9) return fmt::format("{:.3g} GB", b / 1e9);
  if (b >= 1e6) return fmt::format("{:.3g} MB", b / 1e6);
  return fmt::format("{:.3g} kB", b / 1e3);
}

// The machine's memory, or a cgroup's limit on it if that is lower.
double memory_of_machine() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  double bytes = pages > 0 && page > 0 ? double(pages) * double(page) : 0;
  for (const char* path :
       {"/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"}) {
    std::ifstream in(path);
    double limit = 0;
    if (in >> limit && limit > 0 && (bytes == 0 || limit < bytes)) bytes = limit;
  }
  return bytes;
}

// Collisions per particle per unit time: Enskog's 2 sqrt(pi) n g0(nu) sqrt(T) at the granular
// temperature gravity-driven flow reaches (T ~ g W in the paper's dense channel; g W / 2 gives
// its measured rate, 36), or the scene's initial one if higher.
double rate_of(const Scene& scene) {
  const EngineConfig& e = scene.engine;
  const double nu = scene.area_fraction;
  const double n = e.particles / (e.length * e.width);
  const double t = std::max(e.temperature, e.gravity * e.width / 2);
  return 2 * std::sqrt(std::numbers::pi) * n * henderson_g0(nu) * std::sqrt(t);
}

}  // namespace

double trajectory_frame_bytes(double n) {
  return 16 + 40 * n;
}

double rendered_frame_bytes(const Scene& scene) {
  const double pixels = double(scene.render.frame.width) * double(scene.render.frame.height);
  // A PNG of disks on a flat background: 1-1.5 bytes a pixel (2-3 MB at 1080p); an H.264 frame
  // a few percent of that.
  return (scene.render.frames ? 1.5 * pixels : 0) + (scene.movie.enabled ? 0.1 * pixels : 0);
}

RunEstimate estimate_run(const Scene& scene, double rate, double cpp_left) {
  RunEstimate r;
  const RunSettings& run = scene.run;
  const double n = scene.engine.particles;
  if (rate > 0) {
    r.rate = rate;
  } else {
    r.rate = rate_of(scene);
    // A steady state is found after a few windows at the earliest.
    const double warmup =
        run.warmup_auto ? std::min(run.warmup_max, 2 * run.steady_window) : run.warmup;
    cpp_left = warmup + run.sample;
  }
  r.time = r.rate > 0 ? cpp_left / r.rate : 0;
  if (scene.output.trajectory_every > 0) {
    r.trajectory_frames = r.time / scene.output.trajectory_every;
    // The spool and its copy in run.h5 both exist until run.h5 is complete.
    r.trajectory_bytes = 2 * r.trajectory_frames * trajectory_frame_bytes(n);
  }
  if (scene.render.every > 0) {
    r.render_frames = r.time / scene.render.every;
    r.frame_bytes = r.render_frames * rendered_frame_bytes(scene);
  }
  if (scene.waves.enabled) r.waves_bytes = double(scene.waves.max_bytes());

  // Memory, per disk: the engine's records (~190 bytes), the snapshots and scratch of the run
  // and its statistics (~150), a checkpoint as it is assembled (~2 x the state), and the
  // initial lattice's sites (8 bytes each, many more sites than disks when dilute).
  EngineConfig e = scene.engine;
  double sites = n;
  try {
    sites = std::max(n, double(lattice_capacity(e)));
  } catch (const std::exception&) {
  }
  double memory = n * (256 + 200 + 512) + 8 * sites;
  // A cell grid of the scene's own cell_size: (count + slots) ints per cell, however few disks
  // (the automatic edge keeps the cells within a few per disk, which the per-disk term holds).
  if (e.cell_size > 0) {
    const double edge = std::max(e.cell_size, 1.0);
    const double cells =
        std::max(1.0, std::floor(e.length / edge)) * std::max(1.0, std::floor(e.width / edge));
    const double slots =
        std::min(n, std::floor(2.0 / std::sqrt(3.0) * edge * edge + 2 * edge + 1) + 1);
    r.cell_bytes = 4 * cells * (slots + 1);
    memory += r.cell_bytes;
  }
  const auto& st = scene.stats;
  const double separations = std::ceil(std::min(st.pair_range, e.length / 2) / st.pair_resolution);
  // The accumulators with their block averages, then run.h5's statistics built from them (the
  // observables, one more copy of every array) while they still exist.
  r.stats_bytes = 8.0 * st.bins * (2.0 * st.u_hist_bins + st.cx_hist_bins + 8 * separations) * 4;
  memory += r.stats_bytes;
  if (scene.waves.enabled) {
    // The field and its spectra at the end (bounded by max_megabytes), and what one row of
    // columns needs however small that bound: the accumulators of every group of bins and a row
    // of every band.
    const double columns = WaveField::column_count(e.length, scene.waves.column_width);
    const double bands = 1.0 + double(scene.waves.bands.size());
    r.waves_columns = columns;
    memory += 4 * r.waves_bytes + 8 * columns * (2 * (2 * bands + 1) + 2 * bands) * 2;
  }
  if (scene.render.every > 0)
    memory += 4.0 * scene.render.frame.width * scene.render.frame.height *
              24;  // frames, queues, GL buffers
  if (scene.render.every > 0 && scene.render.spacetime) {
    // The space-time diagram keeps every row (one a frame) until the end.
    const double columns = scene.render.spacetime_columns > 0
                               ? scene.render.spacetime_columns
                               : std::clamp(std::round(e.length), 2.0, 4096.0);
    r.spacetime_bytes = 8 * r.render_frames * (columns + 1);
    memory += r.spacetime_bytes;
  }
  r.memory_bytes = memory + 64e6;  // the program itself, libraries, GL driver
  return r;
}

std::string RunEstimate::disk_text() const {
  std::string out;
  const auto add = [&](const std::string& s) { out += (out.empty() ? "" : ", ") + s; };
  if (trajectory_bytes > 0)
    add(fmt::format("trajectory: {:.3g} frames, {} (twice at the end: its spool and run.h5)",
                    trajectory_frames, bytes_text(trajectory_bytes / 2)));
  if (frame_bytes > 0)
    add(fmt::format("rendered frames: {:.3g}, {}", render_frames, bytes_text(frame_bytes)));
  if (waves_bytes > 0) add(fmt::format("density-wave field: up to {}", bytes_text(waves_bytes)));
  return out;
}

RunLimits run_limits(const Scene& scene, const std::filesystem::path& out) {
  RunLimits l;
  const OutputSettings& o = scene.output;
  if (o.max_disk_auto) {
    struct statvfs fs;
    std::filesystem::path where = out;
    std::error_code ec;
    while (!where.empty() && !std::filesystem::exists(where, ec)) where = where.parent_path();
    if (where.empty()) where = ".";
    l.disk_bytes = ::statvfs(where.c_str(), &fs) == 0 ? double(fs.f_bavail) * double(fs.f_frsize)
                                                      : std::numeric_limits<double>::infinity();
    l.disk_text = fmt::format("output.max_disk_gb = \"auto\" (the {} free in {})",
                              bytes_text(l.disk_bytes), where.string());
  } else {
    l.disk_bytes = o.max_disk_gb * 1e9;
    l.disk_text = fmt::format("output.max_disk_gb = {:g}", o.max_disk_gb);
  }
  if (o.max_memory_auto) {
    const double machine = memory_of_machine();
    l.memory_bytes = machine > 0 ? 0.8 * machine : std::numeric_limits<double>::infinity();
    l.memory_text = fmt::format("output.max_memory_gb = \"auto\" (80 % of the {} of memory)",
                                bytes_text(machine));
  } else {
    l.memory_bytes = o.max_memory_gb * 1e9;
    l.memory_text = fmt::format("output.max_memory_gb = {:g}", o.max_memory_gb);
  }
  return l;
}

void check_run_fits(const Scene& scene, const RunEstimate& e, const RunLimits& l, bool memory) {
  const std::string where = scene.path.string();
  // The density-wave field's own bound (stats/wave_field.cpp), before the run rather than at
  // the end of its warm-up.
  if (scene.waves.enabled && e.waves_columns > 1e8)
    throw RunRefused(fmt::format(
        "{}: waves.column_width = {:g} cuts the channel's {:g} d into {:.3g} columns, more than "
        "1e8; use a larger waves.column_width",
        where, scene.waves.column_width, scene.engine.length, e.waves_columns));
  if (memory && !(e.memory_bytes <= l.memory_bytes)) {
    // The largest parts that scale with the scene rather than with the disks, named with the
    // key that sets them.
    std::string parts;
    const auto part = [&](double bytes, const std::string& what) {
      if (bytes > 0.1 * e.memory_bytes)
        parts += fmt::format(", {} for {}", bytes_text(bytes), what);
    };
    part(e.cell_bytes,
         fmt::format("the cell grid (system.cell_size = {:g})", scene.engine.cell_size));
    part(e.stats_bytes,
         fmt::format("the statistics (stats.pair_resolution = {:g}, stats.bins = {})",
                     scene.stats.pair_resolution, scene.stats.bins));
    part(e.spacetime_bytes, "the space-time diagram (render.spacetime, render.spacetime_columns)");
    throw RunRefused(fmt::format(
        "{}: the run needs about {} of memory for {} disks{}, more than {}; use fewer "
        "particles, or set output.max_memory_gb if the machine has the memory",
        where, bytes_text(e.memory_bytes), scene.engine.particles, parts, l.memory_text));
  }
  if (!(e.disk_bytes() <= l.disk_bytes))
    throw RunRefused(fmt::format(
        "{}: the run would write about {} ({}; over about {:.3g} time units at {:.3g} collisions "
        "per particle per unit time), more than {}; store fewer frames (output.trajectory_every, "
        "render.every), or set output.max_disk_gb",
        where, bytes_text(e.disk_bytes()), e.disk_text(), e.time, e.rate, l.disk_text));
}

}  // namespace gpf
