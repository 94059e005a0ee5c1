#include "scene/scene_rules.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <numbers>

#include "engine/initial_state.hpp"
#include "scene/scene_reader.hpp"

namespace gpf {
namespace scene_detail {
namespace {

// Smallest channel length and periodic width: below three diameters the minimum-image pair
// search of the engine is not meaningful.
constexpr double kMinLength = 3;
constexpr double kMinPeriodicWidth = 3;
// Longest channel: beyond it positions lose the resolution of a collision (and the lattice's
// column count its int).
constexpr double kMaxLength = 1e9;

constexpr std::string_view kXRangeText =
    "[x0, x1] in d with finite x0 < x1 and x1 - x0 <= the channel length, e.g. [0, 40]";
constexpr std::string_view kCxRangeText =
    "cx_min = cx_max = 0 (automatic range) or cx_min < cx_max";

// A folder name in every file system and shell: no option-like "-rf", no "..", not too long for
// renders/<name>/ and a sweep's points below it.
constexpr std::size_t kMaxNameLength = 128;

bool is_valid_name(std::string_view s) {
  if (s.empty() || s.size() > kMaxNameLength || !std::isalnum(static_cast<unsigned char>(s[0])))
    return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-';
  });
}

double channel_length(int particles, double area_fraction, double width) {
  return std::numbers::pi * particles / (4 * area_fraction * width);
}

// Packing beyond what the initial lattice can hold: the engine knows the lattice, so ask it,
// and find the largest area fraction it can place (capacity falls as nu shortens the channel).
void check_packing(const SceneReader& reader, const EngineConfig& engine, double area_fraction) {
  auto capacity_at = [&](double nu) {
    EngineConfig c = engine;
    c.length = channel_length(engine.particles, nu, engine.width);
    return lattice_capacity(c);
  };
  int capacity;
  try {
    capacity = lattice_capacity(engine);
  } catch (const std::exception& e) {
    reader.reject("system", "area_fraction",
                  fmt::format("gives a channel the engine cannot fill ({})", e.what()),
                  "a smaller area_fraction");
  }
  if (capacity >= engine.particles) return;
  // Bisection for the largest nu whose lattice holds N disks; lo always fits.
  double lo = 0, hi = area_fraction;
  try {
    lo = std::min(area_fraction, 1e-6);
    if (capacity_at(lo) < engine.particles) lo = 0;
    for (int iter = 0; iter < 60 && lo > 0; ++iter) {
      const double mid = 0.5 * (lo + hi);
      if (capacity_at(mid) >= engine.particles)
        lo = mid;
      else
        hi = mid;
    }
  } catch (const std::exception&) {
    lo = 0;
  }
  // Rounded down to 4 digits so that the suggested value itself can be placed.
  const double shown = std::floor(lo * 1e4) / 1e4;
  const std::string limit =
      shown > 0 ? fmt::format("area_fraction <= {} for particles = {}, width = {}, {}", shown,
                              engine.particles, format_number(engine.width),
                              engine.boundary_y == BoundaryY::walls ? "walls" : "periodic")
                : "a wider or shorter channel";
  reader.reject("system", "area_fraction",
                fmt::format("packs the disks too densely: the initial lattice holds only {} of "
                            "the {} disks in the {:.4g} x {:.4g} channel",
                            capacity, engine.particles, engine.length, engine.width),
                limit);
}

// The name, then every key the scene gives, in schema order ([stats] before the keys that name
// its bins).
void read_keys(const SceneReader& reader, Scene& scene) {
  const auto name = reader.string("", "name");
  if (!name) reader.missing("", "name");
  if (!is_valid_name(*name))
    reader.reject("", "name", "is not a valid name",
                  allowed_text(*find_key(*find_section(""), "name")));
  scene.name = *name;

  for (const SectionSpec& section : schema::sections())
    for (const KeySpec& key : section.keys) {
      if (section.name.empty() && key.key == "name") continue;
      if (const auto value = reader.read(key, scene.stats.bins)) key.field.set(scene, *value);
    }
}

// Defaults that follow from other keys.
void fill_defaults(const SceneReader& reader, Scene& scene) {
  EngineConfig& e = scene.engine;
  if (!reader.given("collisions", "e_w")) e.e_w = e.e_n;  // the wall as a disk of infinite mass
  RenderSettings& rs = scene.render;
  if (!reader.given("render", "wall_depth"))
    rs.frame.camera.wall_depth = std::min(rs.frame.camera.wall_depth, e.width);
  const StatsConfig& st = scene.stats;
  if (!reader.given("render", "comoving_bins")) rs.comoving_bins = {1, st.bins};
  if (!reader.given("render", "spacetime_bins")) rs.spacetime_bins = {1, st.bins};
}

// Rules beyond a single key's range.
void check_ranges(const SceneReader& reader, const Scene& scene) {
  const EngineConfig& e = scene.engine;
  const StatsConfig& st = scene.stats;
  if (e.gravity > 0 && e.gravity < 1e-6)
    reader.reject("system", "gravity", "is out of range",
                  "gravity = 0 (none) or 1e-6 <= gravity <= 1e6");
  if (e.cell_size > 0 && e.cell_size < 1)
    reader.reject("system", "cell_size", "is out of range",
                  "cell_size = 0 (automatic) or cell_size >= 1");
  // Both given: an explicit range, unless both are 0 (automatic). With only one given, the
  // other keeps its default 0 and cx_max <= cx_min means automatic, as documented.
  if (reader.given("stats", "cx_min") && reader.given("stats", "cx_max") &&
      st.cx_max <= st.cx_min && !(st.cx_min == 0 && st.cx_max == 0))
    reader.reject("stats", "cx_max",
                  fmt::format("is not above stats.cx_min = {}", format_number(st.cx_min)),
                  std::string(kCxRangeText));
  if (!(st.pair_resolution < st.pair_range))
    reader.reject("stats", "pair_resolution",
                  fmt::format("{}is not below stats.pair_range = {}",
                              reader.given("stats", "pair_resolution")
                                  ? ""
                                  : fmt::format("(default {}) ", st.pair_resolution),
                              format_number(st.pair_range)),
                  "0 < pair_resolution < pair_range");
}

// What frames, the space-time diagram, panels and the movie need of each other.
void check_frames(const SceneReader& reader, const Scene& scene) {
  const RenderSettings& rs = scene.render;
  if (rs.frame.camera.kind != CameraKind::channel && !rs.x_range_set)
    reader.fail(
        fmt::format("render.x_range is missing; render.camera = \"{}\" needs it; allowed: {}",
                    name_of(rs.frame.camera.kind), kXRangeText));
  if (rs.spacetime_columns == 1)
    reader.reject("render", "spacetime_columns", "is out of range",
                  "0 (one column per d, at most 4096) or 2 <= spacetime_columns <= 10000");
  if (rs.spacetime && rs.every <= 0)
    reader.reject("render", "spacetime", "needs frames: its rows are taken at the frames",
                  "spacetime = false, or render.every > 0");
  if (!rs.panels.empty() && rs.every <= 0)
    reader.reject("render", "panels", "needs frames to be drawn into",
                  "no panels, or render.every > 0");
  const MovieSettings& ms = scene.movie;
  if (ms.enabled && scene.render.every <= 0)
    reader.reject("movie", "enabled", "needs frames to make a movie from",
                  "enabled = false, or render.every > 0");
  if (!rs.frames && rs.every > 0 && !ms.enabled)
    reader.reject("render", "frames", "leaves the frames nowhere to go without a movie",
                  "frames = true, or movie.enabled = true");
}

// The channel's geometry: what the boundaries and the packing allow, and the [render] and
// [waves] rules that need the channel's length and width. Sets engine.length.
void check_geometry(const SceneReader& reader, Scene& scene) {
  EngineConfig& e = scene.engine;
  const RenderSettings& rs = scene.render;
  if (e.boundary_y == BoundaryY::periodic && e.particles < 2)
    reader.reject("system", "particles",
                  "never collides in a periodic box, so no collision target can be reached",
                  "particles >= 2 when system.boundary_y = \"periodic\"");
  if (e.boundary_y == BoundaryY::periodic && e.width < kMinPeriodicWidth)
    reader.reject("system", "width", "is too narrow for system.boundary_y = \"periodic\"",
                  fmt::format("width >= {} when periodic", format_number(kMinPeriodicWidth)));
  e.length = channel_length(e.particles, scene.area_fraction, e.width);
  if (!(e.length <= kMaxLength))
    reader.reject("system", "area_fraction",
                  fmt::format("gives a channel length L = pi N / (4 nu W) = {:.4g} d for "
                              "particles = {} and width = {}, longer than {:g} d",
                              e.length, e.particles, format_number(e.width), kMaxLength),
                  fmt::format("area_fraction >= {:.4g} for these particles and width",
                              std::numbers::pi * e.particles / (4 * kMaxLength * e.width)));
  if (e.length < kMinLength) {
    const double max_nu = std::numbers::pi * e.particles / (4 * kMinLength * e.width);
    reader.reject(
        "system", "area_fraction",
        fmt::format("gives a channel length L = pi N / (4 nu W) = {:.4g} < {} for particles = {} "
                    "and width = {}",
                    e.length, format_number(kMinLength), e.particles, format_number(e.width)),
        fmt::format("L >= {}, i.e. area_fraction <= {:.4g} (or more particles)",
                    format_number(kMinLength), std::floor(max_nu * 1e4) / 1e4));
  }
  // [render] rules that need the channel's geometry.
  if (rs.frame.camera.kind == CameraKind::wall && e.boundary_y != BoundaryY::walls)
    reader.reject("render", "camera", "shows a wall, but this channel has none",
                  "\"channel\" or \"window\" when system.boundary_y = \"periodic\"");
  if (rs.x_range_set && rs.frame.camera.x1 - rs.frame.camera.x0 > e.length * (1 + 1e-12))
    reader.reject("render", "x_range",
                  fmt::format("is longer than the channel (L = {:.4g})", e.length),
                  std::string(kXRangeText));
  if (rs.frame.camera.wall_depth > e.width)
    reader.reject("render", "wall_depth",
                  fmt::format("is deeper than the channel is wide (system.width = {})",
                              format_number(e.width)),
                  "0 < wall_depth <= system.width");
  if (scene.waves.enabled && e.length / scene.waves.column_width < 8)
    reader.reject("waves", "column_width",
                  fmt::format("gives fewer than 8 columns in the channel (L = {:.4g})", e.length),
                  fmt::format("column_width <= L / 8 = {:.4g}", e.length / 8));
  check_packing(reader, e, scene.area_fraction);
}

}  // namespace

Scene build_scene(const toml::table& file, const std::string& text,
                  const std::filesystem::path& path, const std::vector<std::string>& overrides,
                  const std::vector<LabelledOverride>& labelled) {
  const std::string where = path.string();
  SceneReader reader(file, text, where);
  for (const auto& o : overrides) reader.add_override(o);
  for (const auto& o : labelled) reader.add_override(o.argument, o.label);
  reader.check_layout();

  Scene scene;
  scene.path = path;
  scene.text = text;
  scene.overrides = overrides;
  for (const auto& o : labelled) scene.overrides.push_back(o.argument);
  for (const auto& [key, node] : sweep_entries(file)) scene.swept_keys.push_back(key);
  read_keys(reader, scene);
  fill_defaults(reader, scene);
  check_ranges(reader, scene);
  check_frames(reader, scene);
  check_geometry(reader, scene);
  return scene;
}

}  // namespace scene_detail

Scene parse_scene(const std::string& text, const std::filesystem::path& path,
                  const std::vector<std::string>& overrides) {
  const toml::table file = scene_detail::parse_toml(text, path.string());
  return scene_detail::build_scene(file, text, path, overrides, {});
}

Scene load_scene(const std::filesystem::path& path, const std::vector<std::string>& overrides) {
  return parse_scene(scene_detail::read_scene_text(path), path, overrides);
}

}  // namespace gpf
