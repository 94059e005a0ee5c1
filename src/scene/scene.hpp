#pragma once
// A scene: one TOML file that says what to simulate and how long. Every key is checked: an
// unknown key, a wrong type or a value out of range is a SceneError naming file, key and the
// allowed values.
#include <filesystem>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include "engine/config.hpp"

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
};

// [stats]: how the bin-wise statistics are taken (src/stats/channel_statistics.hpp).
struct StatsSettings {
  int bins = 18;
  std::string mean = "bin_instantaneous";  // or "bin_time_averaged", "channel_instantaneous"
  int u_hist_bins = 81;
  double u_hist_max = 8;
  int cx_hist_bins = 100;
  double cx_min = 0, cx_max = 0;  // cx_max <= cx_min: range fixed at the first sample
  double pair_range = 20;
  double pair_resolution = 0.1;
  int blocks = 20;
};

// [output]: what is written besides summary.json and run.h5.
struct OutputSettings {
  double trajectory_every = 0;    // time between stored frames; 0 = no trajectory
  double checkpoint_every = 300;  // wall-clock seconds between checkpoints; 0 = none
};

// One overlay panel of [render] panels (src/render/plot/overlay.hpp, docs/scenes.md).
struct PanelSettings {
  std::string kind;             // "pdf_ux", "pdf_uy", "Ux", "T" or "nu"
  std::vector<int> bins;        // pdf panels: the bins (1-based) drawn, one curve each
  bool at_auto = true;          // no `at`: stacked in the column at the right of the frame
  double at[4] = {0, 0, 0, 0};  // x, y, width, height as fractions of the frame (top-left origin)
};

// [render]: PNG frames drawn during the run (src/render/frame/frame_renderer.hpp, docs/scenes.md).
struct RenderSettings {
  double every = 0;    // time between frames; 0 = no frames
  bool frames = true;  // PNG files of the frames (false: only the movie, needs [movie])
  int width = 1920, height = 1080;
  std::string color_by = "ux";    // "ux", "uy", "speed", "cx" or "density"
  std::string colormap = "auto";  // "auto", "viridis" or "coolwarm"
  bool range_auto = true;         // range = "auto": fixed from the first rendered frame
  double range_lo = 0, range_hi = 0;
  std::string gl = "auto";  // "auto", "osmesa" or "egl"
  // Camera (src/render/frame/camera.hpp): "channel", "window" (x_range) or "wall" (x_range, wall,
  // wall_depth); comoving moves it with the mean c_x of bins comoving_bins.
  std::string camera = "channel";
  bool x_range_set = false;
  double x_lo = 0, x_hi = 0;
  std::string wall = "bottom";  // or "top"
  double wall_depth = 6;
  bool comoving = false;
  int comoving_lo = 1, comoving_hi = 0;  // 0: stats.bins (filled in by the reader)
  bool bin_lines = false, bin_numbers = false;
  // DIR/spacetime.png (src/render/frame/spacetime.hpp): area fraction of bins spacetime_lo ... hi.
  bool spacetime = false;
  int spacetime_lo = 1, spacetime_hi = 0;  // 0: stats.bins (filled in by the reader)
  int spacetime_columns = 0;               // 0: one per d of channel length, at most 4096
  // Colour range of the diagram; "auto": from the diagram's own values when it is drawn.
  bool spacetime_range_auto = false;
  double spacetime_range_lo = 0, spacetime_range_hi = kClosePacking;
  int window = 50;  // frames the overlay panels average over
  std::vector<PanelSettings> panels;
};

// [movie]: DIR/movie.mp4 made from [render]'s frames at the end of a run (docs/scenes.md).
struct MovieSettings {
  bool enabled = false;
  int fps = 30;
  int crf = 23;                     // x264 constant rate factor, 0 (lossless) .. 51
  std::string preset = "veryfast";  // an x264 preset name
};

struct Scene {
  std::string name;                    // output goes to renders/<name>/ unless --out is given
  std::filesystem::path path;          // the file it came from
  std::string text;                    // the file's text, as read
  std::vector<std::string> overrides;  // --set arguments applied on top, in order
  // The keys listed in the file's [sweep] section, as written ("system.area_fraction"); empty
  // for a plain scene. parse_scene only records them: parse_sweep validates the section.
  std::vector<std::string> swept_keys;
  double area_fraction = 0;  // mean nu; engine.length follows from it
  EngineConfig engine;
  RunSettings run;
  StatsSettings stats;
  OutputSettings output;
  RenderSettings render;
  MovieSettings movie;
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
};

struct Sweep {
  std::string name;
  std::filesystem::path path;
  std::vector<std::string> keys;  // in file order; the first varies slowest
  std::vector<SweepPoint> points;
};

// Reads a scene file with or without [sweep] (a plain scene is a sweep of one point) and
// validates every point; overrides (--set) apply to all points and may not name a swept key.
// Throws SceneError naming the file, sweep."key" and the allowed values.
Sweep load_sweep(const std::filesystem::path& path, const std::vector<std::string>& overrides = {});
Sweep parse_sweep(const std::string& text, const std::filesystem::path& path,
                  const std::vector<std::string>& overrides = {});

}  // namespace gpf
