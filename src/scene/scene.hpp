#pragma once
// A scene: one TOML file that says what to simulate and how long. Every key is declared once, in
// the schema (src/scene/schema.cpp), with its type, unit, default, allowed values and meaning;
// the structs below hold the values read. An unknown key, a wrong type or a value out of range is
// a SceneError naming file, key and the allowed values.
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include "common/vocabulary.hpp"
#include "engine/config.hpp"
#include "render/frame/frame_options.hpp"
#include "stats/stats_config.hpp"
#include "stats/wave_settings.hpp"

namespace gpf {

class SceneError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RunSettings {
  double warmup = 1e5;         // collisions per particle before sampling (if not warmup_auto)
  bool warmup_auto = false;    // warmup = "auto": sample once the flow is steady
  double warmup_max = 1e6;     // with "auto": give up waiting after this many per particle
  double steady_window = 2e4;  // with "auto": collisions per particle the flow must stay flat
  double sample = 3e5;         // collisions per particle while sampling
  double sample_every = 0;     // time between samples; 0 = derived from the collision time
  int replicas = 1;            // independent seeds per point, run by gpf sweep
};

// [output]: what is written besides summary.json and run.h5.
struct OutputSettings {
  double trajectory_every = 0;    // time between stored frames; 0 = no trajectory
  double checkpoint_every = 300;  // wall-clock seconds between checkpoints; 0 = none
  double log_every = 60;          // wall-clock seconds between progress lines off a terminal
  // Bounds on what a run writes and needs (run/run_estimate.hpp); auto: the free disk space,
  // 80 % of the memory.
  bool max_disk_auto = true;
  double max_disk_gb = 0;
  bool max_memory_auto = true;
  double max_memory_gb = 0;
};

// [render]: frames drawn during the run. What each frame looks like is the renderer's own
// FrameOptions, filled by the keys width, height, color_by, colormap, range, gl, camera, x_range,
// wall, wall_depth, bin_lines and bin_numbers; the rest is when frames are drawn and what comes
// with them.
struct RenderSettings {
  double every = 0;    // time between frames; 0 = no frames
  bool frames = true;  // PNG files of the frames (false: only the movie, needs [movie])
  // range = "auto": fixed from the first rendered frame; camera.wall_depth: at most the
  // channel's width (filled in by the reader).
  render::FrameOptions frame;
  bool x_range_set = false;
  bool comoving = false;
  BinBand comoving_bins;                    // hi = 0: stats.bins (filled in by the reader)
  std::optional<double> comoving_velocity;  // set: the co-moving camera moves at this velocity
  bool bin_lines = false, bin_numbers = false;
  bool spacetime = false;  // DIR/spacetime.png
  BinBand spacetime_bins;
  bool spacetime_range_auto = false;
  double spacetime_range_lo = 0, spacetime_range_hi = kClosePacking;
  int spacetime_columns = 0;  // 0: one per d of channel length, at most 4096
  int window = 50;            // frames the overlay panels average over
  std::vector<Panel> panels;
};

// [movie]: DIR/movie.mp4 made from [render]'s frames.
struct MovieSettings {
  bool enabled = false;
  int fps = 30;
  // Chosen by measurement on the bundled 1080p movies (docs/performance.md#movie-size): a third
  // of the size of ultrafast/23 at an SSIM of 0.978, and still faster than real time.
  int crf = 28;                      // x264 constant rate factor, 0 (lossless) .. 51
  std::string preset = "superfast";  // an x264 preset name
};

struct Scene {
  std::string name;                    // output goes to renders/<name>/ unless --out is given
  std::filesystem::path path;          // the file it came from
  std::string text;                    // the file's text, as read
  std::vector<std::string> overrides;  // --set arguments applied on top, in order
  // The keys listed in the file's [sweep] section, as written ("system.area_fraction"); empty
  // for a plain scene. parse_scene only records them: parse_sweep validates the section.
  std::vector<std::string> swept_keys;
  double area_fraction = 0.56;  // mean nu; engine.length follows from it
  EngineConfig engine;
  RunSettings run;
  StatsConfig stats;  // [stats]
  OutputSettings output;
  RenderSettings render;
  MovieSettings movie;
  WaveSettings waves;  // [waves]
};

// Reads and validates a scene; each override is "section.key=value" with a TOML value.
Scene load_scene(const std::filesystem::path& path, const std::vector<std::string>& overrides = {});

// Same from text already in memory (path is used in messages only).
Scene parse_scene(const std::string& text, const std::filesystem::path& path,
                  const std::vector<std::string>& overrides = {});

// ---- sweeps ------------------------------------------------------------------------------
// A sweep is a scene file with a [sweep] section of "section.key" = [values]. Every point of the
// cartesian product is the base scene plus one --set override per swept key, so it is an
// ordinary Scene with the same validation (docs/scenes.md, "Sweeps").

struct SweepValue {
  std::string toml;    // as a TOML value, as written in the file: 0.015, "auto"
  std::string folder;  // as it appears in the folder name: 0.015, auto
  std::variant<std::int64_t, double, bool, std::string> value;
};

struct SweepPoint {
  std::string folder;  // "area_fraction=0.015,e_n=0.99"; "" for a plain scene (no [sweep])
  std::vector<std::pair<std::string, SweepValue>> parameters;  // full key, value; in key order
  std::vector<std::string> overrides;  // "system.area_fraction=0.015", ... (without --set)
  Scene scene;  // the base scene with the command line's and the point's overrides, validated
  // With run.replicas = R > 1 every point becomes R points of seeds s, s + 1, ..., s + R - 1
  // (s = system.seed) in "<folder>/seed=<s>": replica is 0..R-1 and replica_of the folder of
  // the point they replicate ("" for a plain scene). replica is -1 without replicas.
  int replica = -1;
  std::string replica_of;
};

struct Sweep {
  std::string name;
  std::filesystem::path path;
  std::vector<std::string> keys;  // in file order; the first varies slowest
  std::vector<SweepPoint> points;
  int replicas = 1;  // run.replicas: points of one replica group are consecutive
};

// Reads a scene file with or without [sweep] (a plain scene is a sweep of one point) and
// validates every point; overrides (--set) apply to all points and may not name a swept key.
// Throws SceneError naming the file, sweep."key" and the allowed values.
Sweep load_sweep(const std::filesystem::path& path, const std::vector<std::string>& overrides = {});
Sweep parse_sweep(const std::string& text, const std::filesystem::path& path,
                  const std::vector<std::string>& overrides = {});

}  // namespace gpf
