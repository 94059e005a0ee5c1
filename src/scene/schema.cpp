#include "scene/schema.hpp"

#include <fmt/format.h>

#include <cmath>
#include <fstream>

namespace gpf::schema {
namespace {

// [lo, inf), (lo, inf), (lo, hi], (lo, hi), [lo, hi]
constexpr Bounds at_least(double lo) {
  return {lo, kInf, false, false};
}
constexpr Bounds above(double lo) {
  return {lo, kInf, true, false};
}
constexpr Bounds half_open(double lo, double hi) {
  return {lo, hi, true, false};
}
constexpr Bounds open(double lo, double hi) {
  return {lo, hi, true, true};
}
constexpr Bounds closed(double lo, double hi) {
  return {lo, hi, false, false};
}

template <class E>
constexpr auto names_of() {
  constexpr auto& entries = NameTable<E>::entries;
  std::array<std::string_view, entries.size()> names{};
  for (std::size_t i = 0; i < entries.size(); ++i) names[i] = entries[i].second;
  return names;
}
template <class E>
inline constexpr auto kNames = names_of<E>();

constexpr std::string_view kPresets[] = {"ultrafast", "superfast", "veryfast", "faster",  "fast",
                                         "medium",    "slow",      "slower",   "veryslow"};

}  // namespace

// Bindings: each macro ties a kind of value to the Scene member(s) it fills.
#define GPF_INT(m)                                                                        \
  Binding {                                                                               \
    Kind::integer,                                                                        \
        [](Scene& s, const Value& v) { s.m = decltype(s.m)(std::get<std::int64_t>(v)); }, \
        [](const Scene& s) -> Value { return std::int64_t(s.m); }                         \
  }
// A value stored as it is read: T is the Value alternative and the member's type.
#define GPF_PLAIN(kind, T, m)                                     \
  Binding {                                                       \
    kind, [](Scene& s, const Value& v) { s.m = std::get<T>(v); }, \
        [](const Scene& s) -> Value { return s.m; }               \
  }
// A number that may be absent (std::optional<double>): absent reads back as NaN, which the JSON
// echo writes as null and the bounds refuse as a value.
#define GPF_OPTIONAL_REAL(m)                                                 \
  Binding {                                                                  \
    Kind::real, [](Scene& s, const Value& v) { s.m = std::get<double>(v); }, \
        [](const Scene& s) -> Value {                                        \
          return s.m.value_or(std::numeric_limits<double>::quiet_NaN());     \
        }                                                                    \
  }
#define GPF_REAL(m) GPF_PLAIN(Kind::real, double, m)
#define GPF_BOOL(m) GPF_PLAIN(Kind::boolean, bool, m)
#define GPF_STRING(m) GPF_PLAIN(Kind::string, std::string, m)
#define GPF_BAND(m) GPF_PLAIN(Kind::bin_band, BinBand, m)
#define GPF_BANDS(m) GPF_PLAIN(Kind::bin_bands, std::vector<BinBand>, m)
#define GPF_PANELS(m) GPF_PLAIN(Kind::panels, std::vector<Panel>, m)
#define GPF_NAMED_STRING(m, list, what_text)                                        \
  Binding {                                                                         \
    Kind::choice, [](Scene& s, const Value& v) { s.m = std::get<std::string>(v); }, \
        [](const Scene& s) -> Value { return s.m; }, list, what_text                \
  }
#define GPF_CHOICE(m)                                                      \
  Binding {                                                                \
    Kind::choice,                                                          \
        [](Scene& s, const Value& v) {                                     \
          s.m = *from_name<decltype(s.m)>(std::get<std::string>(v));       \
        },                                                                 \
        [](const Scene& s) -> Value { return std::string(name_of(s.m)); }, \
        kNames<decltype(Scene{}.m)>, NameTable<decltype(Scene{}.m)>::what  \
  }
#define GPF_REAL_OR_AUTO(FLAG_, m)                 \
  Binding {                                        \
    Kind::real_or_auto,                            \
        [](Scene& s, const Value& v) {             \
          const auto& r = std::get<RealOrAuto>(v); \
          s.FLAG_ = r.is_auto;                     \
          if (!r.is_auto) s.m = r.value;           \
        },                                         \
        [](const Scene& s) -> Value {              \
          return RealOrAuto{s.FLAG_, s.m};         \
        }                                          \
  }
#define GPF_RANGE_OR_AUTO(FLAG_, LO_, HI_)            \
  Binding {                                           \
    Kind::range_or_auto,                              \
        [](Scene& s, const Value& v) {                \
          const auto& r = std::get<RangeOrAuto>(v);   \
          s.FLAG_ = r.is_auto;                        \
          if (!r.is_auto) s.LO_ = r.lo, s.HI_ = r.hi; \
        },                                            \
        [](const Scene& s) -> Value {                 \
          return RangeOrAuto{s.FLAG_, s.LO_, s.HI_};  \
        }                                             \
  }
#define GPF_PAIR(FLAG_, LO_, HI_)                      \
  Binding {                                            \
    Kind::pair,                                        \
        [](Scene& s, const Value& v) {                 \
          const auto& r = std::get<OptionalPair>(v);   \
          s.FLAG_ = r.set, s.LO_ = r.lo, s.HI_ = r.hi; \
        },                                             \
        [](const Scene& s) -> Value {                  \
          return OptionalPair{s.FLAG_, s.LO_, s.HI_};  \
        }                                              \
  }

const std::vector<SectionSpec>& sections() {
  // clang-format off
  static const std::vector<SectionSpec> table = {
    {"", {
      {.section = "", .key = "name", .field = GPF_STRING(name),
       .allowed = "1 to 128 letters, digits, '.', '_' and '-', starting with a letter or a "
                  "digit (a folder name that needs no quoting), e.g. name = \"plug-formation\"",
       .default_text = "(required)",
       .meaning = "The run's name. Output goes to `renders/<name>/` (relative to the working "
                  "directory) unless `--out DIR` is given."},
    }},
    {"system", {
      {.section = "system", .key = "particles", .field = GPF_INT(engine.particles),
       .bounds = closed(1, std::numeric_limits<int>::max()),
       .meaning = "Number of disks N. `900.0` is rejected: an integer is required. At least 2 "
                  "when `boundary_y = \"periodic\"`."},
      {.section = "system", .key = "width", .field = GPF_REAL(engine.width), .unit = "d",
       .bounds = half_open(1, 1e6),
       .meaning = "Channel width W across the flow (along y); at least 3 when periodic."},
      {.section = "system", .key = "area_fraction", .field = GPF_REAL(area_fraction),
       .bounds = {1e-6, kClosePacking, false, true},
       .meaning = "Mean area fraction nu. Sets the channel length L = pi N / (4 nu W), which "
                  "must be >= 3 d. The initial triangular lattice must also hold N disks; if it "
                  "cannot, the error gives the largest area fraction that can be placed for this "
                  "N and W."},
      {.section = "system", .key = "boundary_y", .field = GPF_CHOICE(engine.boundary_y),
       .meaning = "Walls at y = 0 and y = W, or periodic across the width (for tests). x is "
                  "always periodic."},
      {.section = "system", .key = "gravity", .field = GPF_REAL(engine.gravity), .unit = "g",
       .bounds = closed(0, 1e6), .allowed = "gravity = 0 (none) or 1e-6 <= gravity <= 1e6",
       .meaning = "Gravity along +x (the flow direction); 0 switches it off. Values far from 1 "
                  "only rescale time (by 1/sqrt(gravity)); beyond the allowed range the "
                  "scales of time and velocity leave what double precision resolves."},
      {.section = "system", .key = "seed", .field = GPF_INT(engine.seed), .bounds = at_least(0),
       .meaning = "Seeds the initial placement and velocities. Same seed, same run."},
      {.section = "system", .key = "temperature", .field = GPF_REAL(engine.temperature),
       .unit = "m (d/time)^2", .bounds = closed(1e-12, 1e12),
       .allowed = "1e-12 <= temperature <= 1e12",
       .meaning = "Initial granular temperature per degree of freedom (Maxwellian, zero total "
                  "momentum)."},
      {.section = "system", .key = "cell_size", .field = GPF_REAL(engine.cell_size), .unit = "d",
       .bounds = at_least(0), .allowed = "cell_size = 0 (automatic) or cell_size >= 1",
       .meaning = "Advanced: edge of the engine's cells. 0 chooses it from the density (about "
                  "one disk per cell)."},
    }},
    {"collisions", {
      {.section = "collisions", .key = "e_n", .field = GPF_REAL(engine.e_n),
       .bounds = half_open(0, 1),
       .meaning = "Normal restitution of disk-disk collisions."},
      {.section = "collisions", .key = "e_w", .field = GPF_REAL(engine.e_w),
       .bounds = half_open(0, 1), .default_text = "= `e_n`",
       .meaning = "Normal restitution of disk-wall collisions. Defaults to `e_n` (the wall as a "
                  "disk of infinite mass), also when `e_n` comes from `--set`."},
      {.section = "collisions", .key = "beta_w", .field = GPF_REAL(engine.beta_w),
       .bounds = closed(0, 1),
       .meaning = "Tangential restitution at the walls: c_x' = beta_w c_x. 1 = smooth (the flow "
                  "then accelerates forever), 0 = no slip. The paper's \"smooth\" walls are 0.9."},
      {.section = "collisions", .key = "tc", .field = GPF_REAL(engine.tc), .unit = "time",
       .bounds = at_least(0),
       .meaning = "TC model against inelastic collapse: a collision is elastic if a partner "
                  "collided less than tc ago. 0 switches it off."},
    }},
    {"run", {
      {.section = "run", .key = "warmup", .field = GPF_REAL_OR_AUTO(run.warmup_auto, run.warmup),
       .unit = "collisions per particle", .bounds = at_least(0),
       .meaning = "Collisions per particle before sampling starts. Floats such as `1e5` are "
                  "fine. `\"auto\"` starts sampling once the flow is steady, see below; any other "
                  "string is an error."},
      {.section = "run", .key = "warmup_max", .field = GPF_REAL(run.warmup_max),
       .unit = "collisions per particle", .bounds = above(0),
       .meaning = "With `warmup = \"auto\"`: the longest warm-up. If the flow is not steady by "
                  "then, sampling starts anyway. Accepted but unused when `warmup` is a number."},
      {.section = "run", .key = "steady_window", .field = GPF_REAL(run.steady_window),
       .unit = "collisions per particle", .bounds = above(0),
       .meaning = "With `warmup = \"auto\"`: the window over which flow rate and kinetic energy "
                  "must be flat. It must exceed their correlation time many times over. Accepted "
                  "but unused when `warmup` is a number."},
      {.section = "run", .key = "sample", .field = GPF_REAL(run.sample),
       .unit = "collisions per particle", .bounds = above(0),
       .meaning = "Collisions per particle while sampling. The run stops at the first sample at "
                  "which this many more collisions per particle have happened."},
      {.section = "run", .key = "sample_every", .field = GPF_REAL(run.sample_every),
       .unit = "time", .bounds = at_least(0),
       .allowed = "sample_every = 0 (automatic) or > 0",
       .meaning = "Time between samples (snapshots at fixed times, so averages are time "
                  "averages). 0 = automatic, see below."},
      {.section = "run", .key = "replicas", .field = GPF_INT(run.replicas),
       .bounds = closed(1, 1000),
       .meaning = "Independent runs of the scene, and of every sweep point, with the seeds "
                  "`seed`, `seed + 1`, ..., each in a folder `seed=<s>`, combined into "
                  "`combined.h5` and `combined.json` (replica mean and standard error; see "
                  "[Replicas](#replicas-runreplicas)). Only `gpf sweep` runs them: `gpf run` refuses replicas > 1."},
    }},
    {"stats", {
      {.section = "stats", .key = "bins", .field = GPF_INT(stats.bins), .bounds = closed(1, 1000),
       .meaning = "Number of strips across the width."},
      {.section = "stats", .key = "mean", .field = GPF_CHOICE(stats.mean),
       .meaning = "The mean velocity that fluctuations u = c - M are taken about. "
                  "`bin_instantaneous` is the paper's: the mean of the disks in the strip at that "
                  "sample. It biases <u_x^2> low by a factor (1 - 1/N_bin). `bin_time_averaged` "
                  "is the strip's time average U_x(y). `channel_instantaneous` is the mean c_x "
                  "of the whole channel at that sample."},
      {.section = "stats", .key = "u_hist_bins", .field = GPF_INT(stats.u_hist_bins),
       .bounds = closed(3, 10001),
       .meaning = "Bins of the fine uniform histograms of u / sigma per strip (sigma is the "
                  "strip's standard deviation of u). An even number puts an edge at u = 0, so "
                  "each tail's counts start there; an odd one a bin, which neither tail then "
                  "uses. The stored densities merge them into bins that widen beyond 3 sigma."},
      {.section = "stats", .key = "u_hist_max", .field = GPF_REAL(stats.u_hist_max),
       .unit = "sigma", .bounds = above(0),
       .meaning = "Those histograms cover -u_hist_max <= u / sigma <= u_hist_max. The fraction "
                  "outside is reported."},
      {.section = "stats", .key = "cx_hist_bins", .field = GPF_INT(stats.cx_hist_bins),
       .bounds = closed(3, 100001),
       .meaning = "Bins of the histogram of raw c_x per strip."},
      {.section = "stats", .key = "cx_min", .field = GPF_REAL(stats.cx_min), .unit = "velocity",
       .allowed = "cx_min = cx_max = 0 (automatic range) or cx_min < cx_max",
       .meaning = "Lower end of the c_x histograms. With cx_max <= cx_min (both 0 by default) "
                  "the range is automatic: it is fixed at the first sample to the channel's mean "
                  "c_x +- 2.5 x its largest deviation. If only one of the two is given, the other "
                  "stays 0, so `cx_max = 5` alone gives [0, 5]."},
      {.section = "stats", .key = "cx_max", .field = GPF_REAL(stats.cx_max), .unit = "velocity",
       .allowed = "cx_min = cx_max = 0 (automatic range) or cx_min < cx_max",
       .meaning = "Upper end of the c_x histograms. If both are given, `cx_max` must be above "
                  "`cx_min` unless both are 0."},
      {.section = "stats", .key = "pair_range", .field = GPF_REAL(stats.pair_range), .unit = "d",
       .bounds = above(0),
       .meaning = "Largest separation \\|dx\\| of the pair correlation g(dx) and velocity "
                  "correlations C(dx) per strip. Clamped to L / 2."},
      {.section = "stats", .key = "pair_resolution", .field = GPF_REAL(stats.pair_resolution),
       .unit = "d", .bounds = above(0), .allowed = "0 < pair_resolution < pair_range",
       .meaning = "Width of the dx bins of g and C."},
      {.section = "stats", .key = "pair_every", .field = GPF_INT(stats.pair_every),
       .bounds = closed(0, 1000000), .allowed = "pair_every = 0 (automatic) or >= 1",
       .meaning = "g and C are taken at every pair_every-th sample only: counting the pairs "
                  "costs more than the rest of a sample in a dense channel. 0 = automatic: "
                  "about two partners per disk and sample, K = max(1, round((N / bins) (R / L) "
                  "/ 2)) with R = `pair_range` (12 in the paper's channel, 4 at N = 6000, "
                  "nu = 0.2, 1 in a dilute one). Their averages and errors run over those "
                  "samples (`sampling/pair_samples`)."},
      {.section = "stats", .key = "blocks", .field = GPF_INT(stats.blocks),
       .bounds = closed(2, 10000),
       .meaning = "Minimum number of blocks of consecutive samples used for block-average error "
                  "bars."},
      {.section = "stats", .key = "tail_bootstrap", .field = GPF_INT(stats.tail_bootstrap),
       .bounds = closed(0, 100000),
       .meaning = "Bootstrap resamples behind the error of each maximum-likelihood tail "
                  "exponent (`tails/mle_*/alpha_err`), each redoing the whole fit. 0 or 1 = none: "
                  "the Fisher error (`alpha_err_fisher`) is always stored."},
    }},
    {"output", {
      {.section = "output", .key = "trajectory_every", .field = GPF_REAL(output.trajectory_every),
       .unit = "time", .bounds = at_least(0),
       .allowed = "trajectory_every >= 0 (0 = no trajectory)",
       .meaning = "Time between stored trajectory frames (positions and velocities of all "
                  "disks). 0 = no trajectory."},
      {.section = "output", .key = "checkpoint_every", .field = GPF_REAL(output.checkpoint_every),
       .unit = "wall-clock seconds", .bounds = at_least(0),
       .allowed = "checkpoint_every >= 0 (0 = no checkpoints)",
       .meaning = "Real time between checkpoints of the run. 0 = no checkpoints (SIGTERM, "
                  "SIGINT, SIGUSR1 and SIGHUP still write one before the run stops)."},
      {.section = "output", .key = "log_every", .field = GPF_REAL(output.log_every),
       .unit = "wall-clock seconds", .bounds = at_least(0),
       .allowed = "log_every >= 0 (0 = no progress lines)",
       .meaning = "Real time between the progress lines a run writes to stderr when that is not "
                  "a terminal (a batch job's log, `nohup`): phase, collisions per particle, "
                  "rate, ETA and the balances so far. On a terminal the live line shows instead; "
                  "`--quiet` silences both."},
      {.section = "output", .key = "max_disk_gb",
       .field = GPF_REAL_OR_AUTO(output.max_disk_auto, output.max_disk_gb), .unit = "GB",
       .bounds = above(0),
       .meaning = "Bound on what the run writes: trajectory, PNG frames, movie, density-wave "
                  "field. A run whose estimate (from the scene, before it starts, and again "
                  "with the measured collision rate when sampling begins) exceeds it is "
                  "refused with the estimate; one that reaches it while running stops with an "
                  "error. `\"auto\"`: the free space of the output folder's file system when the "
                  "run starts."},
      {.section = "output", .key = "max_memory_gb",
       .field = GPF_REAL_OR_AUTO(output.max_memory_auto, output.max_memory_gb), .unit = "GB",
       .bounds = above(0),
       .meaning = "Bound on the memory the run may need (engine, statistics, checkpoint, "
                  "frames, density-wave field), estimated from the scene before anything is "
                  "allocated; above it the run is refused with the estimate. `\"auto\"`: 80 % "
                  "of the machine's memory (or of the cgroup's limit, if lower)."},
    }},
    {"render", {
      {.section = "render", .key = "every", .field = GPF_REAL(render.every), .unit = "time",
       .bounds = at_least(0), .allowed = "every >= 0 (0 = no frames)",
       .meaning = "Simulated time between frames. 0 = no frames."},
      {.section = "render", .key = "frames", .field = GPF_BOOL(render.frames),
       .allowed = "true or false; false needs movie.enabled = true",
       .meaning = "Whether each frame is also written as `DIR/frames/frame_%06d.png`. `false`: "
                  "the frames go only into the movie, which spares the PNG writing (it costs more "
                  "than drawing and encoding a frame) and the disk space (2-3 MB a 1080p frame). "
                  "A resumed run's movie is complete either way (see `[movie]`)."},
      {.section = "render", .key = "width", .field = GPF_INT(render.frame.width), .unit = "pixels",
       .bounds = closed(16, 8192), .meaning = "Width of each frame."},
      {.section = "render", .key = "height", .field = GPF_INT(render.frame.height),
       .unit = "pixels", .bounds = closed(16, 8192), .meaning = "Height of each frame."},
      {.section = "render", .key = "color_by", .field = GPF_CHOICE(render.frame.field),
       .meaning = "What colours each disk. `ux`, `uy`: the fluctuating velocity u = c - M, M the "
                  "instantaneous mean velocity of the disks in the same strip (`stats.bins` "
                  "strips across the width; the paper's bin-local mean). `speed`: \\|u\\| of that "
                  "fluctuating velocity. `cx`: lab-frame c_x. `density`: the local area fraction "
                  "around each disk (below). Velocities in sqrt(g d) (sqrt(T0/m) without "
                  "gravity)."},
      {.section = "render", .key = "colormap", .field = GPF_CHOICE(render.frame.colormap),
       .meaning = "`auto`: the diverging cool-warm map for the fluctuations `ux` and `uy` "
                  "(centred on 0), viridis for `speed`, `density` and `cx` (the lab-frame c_x of "
                  "a channel flow is mostly of one sign, so a sequential map shows its profile "
                  "best)."},
      {.section = "render", .key = "range",
       .field = GPF_RANGE_OR_AUTO(render.frame.range_auto, render.frame.range_lo,
                                  render.frame.range_hi),
       .unit = "as the field",
       .allowed = "\"auto\" or [lo, hi] with finite numbers lo < hi, e.g. range = [-0.5, 0.5]",
       .meaning = "The values at the two ends of the colour bar; values outside get the end "
                  "colours. `auto`: for `density`, [0, 0.9069] (empty to hexagonal close "
                  "packing: a plug that forms later does not saturate); for the other fields set "
                  "once, from the first rendered frame, to its 2 % and 98 % percentiles of the "
                  "field (for `ux` and `uy`, symmetric: [-p, p] with p the 98 % percentile of "
                  "\\|u\\|), and then kept for the whole run, so that a colour means the same value "
                  "in every frame. A resumed run keeps the range of the first frame (it is stored "
                  "in the checkpoint)."},
      {.section = "render", .key = "gl", .field = GPF_CHOICE(render.frame.backend),
       .meaning = "The OpenGL backend. `auto` tries EGL (surfaceless), then OSMesa."},
      {.section = "render", .key = "camera", .field = GPF_CHOICE(render.frame.camera.kind),
       .meaning = "What the frame shows. `channel`: the whole channel (long ones in stacked "
                  "strips). `window`: the x range `x_range`, across the whole width. `wall`: a "
                  "close-up of the band of `wall_depth` next to the wall `wall`, over `x_range` "
                  "(e.g. near-wall structure at a rough wall). Every camera keeps the aspect "
                  "ratio and the exact disk radius in pixels, draws periodic images across x = 0 "
                  "/ L and the walls in view, and cuts a view much wider than the frame into "
                  "stacked strips."},
      {.section = "render", .key = "x_range",
       .field = GPF_PAIR(render.x_range_set, render.frame.camera.x0, render.frame.camera.x1),
       .unit = "d",
       .allowed = "[x0, x1] in d with finite x0 < x1 and x1 - x0 <= the channel length, e.g. "
                  "[0, 40]",
       .default_text = "(none)",
       .meaning = "The x range a `window` or `wall` camera shows (required by them); it may cross "
                  "x = 0 or x = L (periodic images are drawn). Ignored by `camera = \"channel\"` "
                  "(not an error, so that one scene can switch cameras with `--set "
                  "render.camera=...`)."},
      {.section = "render", .key = "wall", .field = GPF_CHOICE(render.frame.camera.wall),
       .meaning = "The wall of a `wall` camera (`bottom`: y = 0, bin 1; `top`: y = W, the last "
                  "bin); ignored by the others."},
      {.section = "render", .key = "wall_depth", .field = GPF_REAL(render.frame.camera.wall_depth),
       .unit = "d", .bounds = above(0), .allowed = "0 < wall_depth <= system.width",
       .default_text = "6 (system.width if narrower)",
       .meaning = "The band of y a `wall` camera shows next to its wall; ignored by the others."},
      {.section = "render", .key = "comoving", .field = GPF_BOOL(render.comoving),
       .allowed = "true or false",
       .meaning = "Moves the camera along x with the flow, so that a plug travelling with it "
                  "stands still: the camera's x offset X is the integral of the mean c_x of the "
                  "disks in `comoving_bins` over time, by the trapezoidal rule between "
                  "consecutive frames, X = 0 at the first frame, kept in [0, L); or, with "
                  "`comoving_velocity`, X = comoving_velocity t. Deterministic (a resumed run "
                  "stores X in its checkpoint). `window` and `wall` cameras move their `x_range` "
                  "by X."},
      {.section = "render", .key = "comoving_bins", .field = GPF_BAND(render.comoving_bins),
       .unit = "bins", .allowed = "[lo, hi], integers 1 <= lo <= hi <= stats.bins, e.g. [9, 10]",
       .default_text = "[1, stats.bins]",
       .meaning = "The bins (1 at y = 0) whose disks' mean c_x moves a co-moving camera: all of "
                  "them follow the mean flow; the centre bins (e.g. [8, 11] of 18) follow a "
                  "plug."},
      {.section = "render", .key = "comoving_velocity",
       .field = GPF_OPTIONAL_REAL(render.comoving_velocity), .unit = "sqrt(g d)",
       .bounds = open(-kInf, kInf),
       .allowed = "a finite number, e.g. comoving_velocity = 2.5 (negative: upstream)",
       .default_text = "(none)",
       .meaning = "With `comoving = true`: the camera moves at this constant velocity instead of "
                  "the mean c_x of `comoving_bins`, X = comoving_velocity t (t from the start of "
                  "the run) kept in [0, L), so that density waves moving at their phase speed "
                  "stand still (`gpf render --comoving-velocity waves` takes the phase speed "
                  "measured by `[waves]`). Ignored without `comoving = true`."},
      {.section = "render", .key = "bin_lines", .field = GPF_BOOL(render.frame.bin_lines),
       .allowed = "true or false",
       .meaning = "Dashed lines between the `stats.bins` bins, over the disks."},
      {.section = "render", .key = "bin_numbers", .field = GPF_BOOL(render.frame.bin_numbers),
       .allowed = "true or false",
       .meaning = "The bins' numbers (1 at y = 0) left of each strip."},
      {.section = "render", .key = "spacetime", .field = GPF_BOOL(render.spacetime),
       .allowed = "true or false; true needs render.every > 0",
       .meaning = "Also write `DIR/spacetime.png`, a space-time diagram of the area fraction in "
                  "the band `spacetime_bins` (below)."},
      {.section = "render", .key = "spacetime_bins", .field = GPF_BAND(render.spacetime_bins),
       .unit = "bins", .allowed = "[lo, hi], integers 1 <= lo <= hi <= stats.bins, e.g. [9, 10]",
       .default_text = "[1, stats.bins]",
       .meaning = "The band of bins the diagram averages over."},
      {.section = "render", .key = "spacetime_range",
       .field = GPF_RANGE_OR_AUTO(render.spacetime_range_auto, render.spacetime_range_lo,
                                  render.spacetime_range_hi),
       .unit = "area fraction",
       .allowed = "\"auto\" or [lo, hi] with finite numbers lo < hi, e.g. spacetime_range = "
                  "[0.3, 0.9]",
       .meaning = "Colour range of the diagram. `\"auto\"`: the 1st to 99th percentile of its "
                  "values (at least 0.02 wide), taken each time the diagram is written, so that "
                  "weak density waves stand out."},
      {.section = "render", .key = "spacetime_columns", .field = GPF_INT(render.spacetime_columns),
       .bounds = closed(0, 10000),
       .allowed = "an integer, 0 (one column per d, at most 4096) or 2 <= spacetime_columns <= "
                  "10000",
       .meaning = "Columns across x; 0: one per d of channel length (round(L), at most 4096)."},
      {.section = "render", .key = "window", .field = GPF_INT(render.window), .unit = "frames",
       .bounds = closed(1, 100000),
       .meaning = "The overlay panels show statistics over the last `window` frames (fewer at "
                  "the start)."},
      {.section = "render", .key = "panels", .field = GPF_PANELS(render.panels),
       .allowed = "an array of tables {kind = \"pdf_ux\" | \"pdf_uy\" | \"Ux\" | \"T\" | \"nu\" | "
                  "\"nu_x\", "
                  "bins = [...] (pdf panels only), at = [x, y, w, h] (optional, fractions of the "
                  "frame)}, e.g. panels = [{kind = \"pdf_ux\", bins = [1, 9]}, {kind = \"Ux\"}]",
       .meaning = "Live overlay panels burned into every frame (see below); needs `every > 0`."},
    }},
    {"movie", {
      {.section = "movie", .key = "enabled", .field = GPF_BOOL(movie.enabled),
       .allowed = "true or false; true needs render.every > 0",
       .meaning = "Whether to write the movie."},
      {.section = "movie", .key = "fps", .field = GPF_INT(movie.fps), .unit = "frames per second",
       .bounds = closed(1, 240),
       .meaning = "Playback rate. With `render.every` = dt, one second of movie shows 30 dt of "
                  "simulated time."},
      {.section = "movie", .key = "crf", .field = GPF_INT(movie.crf), .bounds = closed(0, 51),
       .meaning = "x264's constant rate factor: 0 is lossless, each +6 roughly halves the file. "
                  "28 with `superfast` makes the bundled 1080p movies about 10 Mb/s."},
      {.section = "movie", .key = "preset",
       .field = GPF_NAMED_STRING(movie.preset, kPresets, "an x264 preset"),
       .meaning = "x264's speed against size. `ultrafast` files are 1.6 times larger at the same "
                  "crf; `veryfast` and slower are smaller but no longer faster than real time "
                  "on two cores."},
    }},
    {"waves", {
      {.section = "waves", .key = "enabled", .field = GPF_BOOL(waves.enabled),
       .allowed = "true or false",
       .meaning = "Sample the area fraction nu(x, t) and the flux j(x, t) along the channel in "
                  "columns, on their own clock while the run samples, store them in run.h5 and "
                  "analyse them for density waves (docs/density-waves.md)."},
      {.section = "waves", .key = "column_width", .field = GPF_REAL(waves.column_width),
       .unit = "d", .bounds = closed(0.1, 1000),
       .meaning = "Width of the columns along x; the channel holds round(L / column_width) "
                  "columns of equal width."},
      {.section = "waves", .key = "bands", .field = GPF_BANDS(waves.bands), .unit = "bins",
       .allowed = "a list of [lo, hi] bands, integers 1 <= lo <= hi <= stats.bins, at most 16, "
                  "e.g. bands = [[1, 3], [8, 11]]",
       .default_text = "[]",
       .meaning = "Bands of bins sampled besides the whole width (always band 0); a disk "
                  "belongs to a band by its centre's bin."},
      {.section = "waves", .key = "every", .field = GPF_REAL_OR_AUTO(waves.every_auto, waves.every),
       .unit = "time", .bounds = above(0),
       .meaning = "Time between samples of the field. `\"auto\"`: chosen at the start of sampling "
                  "so that the fastest band moves less than one column per sample in the frame "
                  "of the columns (`frame`)."},
      {.section = "waves", .key = "frame", .field = GPF_CHOICE(waves.frame),
       .meaning = "`mean_flow`: the columns move with the channel's mean flow measured at the "
                  "start of sampling, so that the field can be sampled less often without "
                  "aliasing; `lab`: the columns stand still. Phase speeds are reported in the "
                  "lab frame either way."},
      {.section = "waves", .key = "max_megabytes", .field = GPF_REAL(waves.max_megabytes),
       .unit = "MB", .bounds = closed(1, 1e6),
       .meaning = "Bound on the stored field (nu and j of every band): beyond it the oldest "
                  "rows are dropped, and run.h5 says how many."},
      {.section = "waves", .key = "transits", .field = GPF_REAL(waves.transits), .unit = "1",
       .bounds = closed(0, 1e4),
       .meaning = "Sample at least this many transits of the box relative to the flow, "
                  "L / |c - U| each (c the whole width's phase speed, U its mean flow, both "
                  "measured as the run goes), beyond `run.sample`: the length of a pattern's own "
                  "clock. Applies when the whole width has a travelling wave; 0 = `run.sample` "
                  "alone."},
      {.section = "waves", .key = "transits_max_factor", .field = GPF_REAL(waves.transits_max_factor),
       .unit = "1", .bounds = closed(1, 1e3),
       .meaning = "Bound on the sampling that `transits` asks for: at most this many times the "
                  "simulated time `run.sample` took; a run that stops there says so "
                  "(`waves/transits_reached` = 0)."},
    }},
  };
  // clang-format on
  return table;
}

#undef GPF_INT
#undef GPF_PLAIN
#undef GPF_REAL
#undef GPF_BOOL
#undef GPF_OPTIONAL_REAL
#undef GPF_STRING
#undef GPF_NAMED_STRING
#undef GPF_CHOICE
#undef GPF_REAL_OR_AUTO
#undef GPF_RANGE_OR_AUTO
#undef GPF_PAIR
#undef GPF_BAND
#undef GPF_BANDS
#undef GPF_PANELS

const SectionSpec* find_section(std::string_view name) {
  for (const auto& s : sections())
    if (s.name == name) return &s;
  return nullptr;
}

const KeySpec* find_key(const SectionSpec& section, std::string_view key) {
  for (const auto& k : section.keys)
    if (k.key == key) return &k;
  return nullptr;
}

std::string full_key(std::string_view section, std::string_view key) {
  return section.empty() ? std::string(key) : fmt::format("{}.{}", section, key);
}

std::string format_number(double v) {
  if (v == std::floor(v) && std::fabs(v) < 1e15) return fmt::format("{}", std::int64_t(v));
  return fmt::format("{}", v);
}

std::string allowed_text(const KeySpec& spec) {
  if (!spec.allowed.empty()) return std::string(spec.allowed);
  if (spec.field.kind == Kind::choice)
    return quoted_alternatives(spec.field.names.data(), spec.field.names.size());
  if (spec.field.kind == Kind::boolean) return "true or false";
  const Bounds& b = spec.bounds;
  const std::string_view k = spec.key;
  std::string range;
  if (spec.field.kind == Kind::real_or_auto) {
    // The bound on the number, without the key: "a number >= 0 or \"auto\"".
    if (b.hi == kInf)
      range = fmt::format("{} {}", b.lo_open ? ">" : ">=", format_number(b.lo));
    else
      range = fmt::format("in {}{}, {}{}", b.lo_open ? "(" : "[", format_number(b.lo),
                          format_number(b.hi), b.hi_open ? ")" : "]");
    return fmt::format("a number {} or \"auto\"", range);
  }
  if (b.hi == kInf)
    range = fmt::format("{} {} {}", k, b.lo_open ? ">" : ">=", format_number(b.lo));
  else
    range = fmt::format("{} {} {} {} {}", format_number(b.lo), b.lo_open ? "<" : "<=", k,
                        b.hi_open ? "<" : "<=", format_number(b.hi));
  return spec.field.kind == Kind::integer ? "an integer, " + range : range;
}

namespace {

std::string band_text(const BinBand& b) {
  return b.hi == 0 ? "[1, stats.bins]" : fmt::format("[{}, {}]", b.lo, b.hi);
}

// A value as a scene file would write it.
std::string value_text(const Value& v) {
  struct Visitor {
    std::string operator()(std::int64_t i) const { return fmt::format("{}", i); }
    std::string operator()(double d) const { return format_number(d); }
    std::string operator()(bool b) const { return b ? "true" : "false"; }
    std::string operator()(const std::string& s) const { return fmt::format("\"{}\"", s); }
    std::string operator()(const RealOrAuto& r) const {
      return r.is_auto ? "\"auto\"" : format_number(r.value);
    }
    std::string operator()(const RangeOrAuto& r) const {
      return r.is_auto ? "\"auto\""
                       : fmt::format("[{}, {}]", format_number(r.lo), format_number(r.hi));
    }
    std::string operator()(const OptionalPair& p) const {
      return p.set ? fmt::format("[{}, {}]", format_number(p.lo), format_number(p.hi)) : "(none)";
    }
    std::string operator()(const BinBand& b) const { return band_text(b); }
    std::string operator()(const std::vector<BinBand>& bands) const {
      std::string out = "[";
      for (std::size_t i = 0; i < bands.size(); ++i) out += (i ? ", " : "") + band_text(bands[i]);
      return out + "]";
    }
    std::string operator()(const std::vector<Panel>& panels) const {
      return panels.empty() ? "[]" : "(panels)";
    }
  };
  return std::visit(Visitor{}, v);
}

nlohmann::ordered_json to_json(const Value& v) {
  using Json = nlohmann::ordered_json;
  struct Visitor {
    Json operator()(std::int64_t i) const { return i; }
    Json operator()(double d) const { return d; }
    Json operator()(bool b) const { return b; }
    Json operator()(const std::string& s) const { return s; }
    Json operator()(const RealOrAuto& r) const { return r.is_auto ? Json("auto") : Json(r.value); }
    Json operator()(const RangeOrAuto& r) const {
      return r.is_auto ? Json("auto") : Json::array({r.lo, r.hi});
    }
    Json operator()(const OptionalPair& p) const {
      return p.set ? Json::array({p.lo, p.hi}) : Json(nullptr);
    }
    Json operator()(const BinBand& b) const { return Json::array({b.lo, b.hi}); }
    Json operator()(const std::vector<BinBand>& bands) const {
      Json out = Json::array();
      for (const BinBand& b : bands) out.push_back(Json::array({b.lo, b.hi}));
      return out;
    }
    Json operator()(const std::vector<Panel>& panels) const {
      Json out = Json::array();
      for (const Panel& p : panels) {
        Json j = {{"kind", name_of(p.kind)}};
        if (!p.bins.empty()) j["bins"] = p.bins;
        if (!p.at_auto) j["at"] = Json::array({p.at[0], p.at[1], p.at[2], p.at[3]});
        out.push_back(j);
      }
      return out;
    }
  };
  return std::visit(Visitor{}, v);
}

}  // namespace

std::string default_text(const KeySpec& spec) {
  if (!spec.default_text.empty()) return std::string(spec.default_text);
  return value_text(spec.field.get(Scene{}));
}

std::string_view type_text(const KeySpec& spec) {
  // In the order of Kind.
  static constexpr std::string_view kTypes[] = {"integer",
                                                "number",
                                                "string",
                                                "boolean",
                                                "string",
                                                "number or `\"auto\"`",
                                                "[lo, hi] or `\"auto\"`",
                                                "[x0, x1]",
                                                "[lo, hi]",
                                                "list of [lo, hi]",
                                                "array of tables"};
  static_assert(std::size(kTypes) == std::size_t(Kind::panels) + 1);
  return kTypes[std::size_t(spec.field.kind)];
}

std::string keys_markdown(std::string_view section) {
  const SectionSpec* s = find_section(section);
  if (!s) return {};
  // Markdown table cells: a literal | must be escaped.
  const auto cell = [](std::string text) {
    std::string out;
    for (std::size_t i = 0; i < text.size(); ++i) {
      if (text[i] == '|' && (i == 0 || text[i - 1] != '\\')) out += '\\';
      out += text[i];
    }
    return out;
  };
  std::string out =
      "| key | type | unit | default | allowed | meaning |\n|---|---|---|---|---|---|\n";
  for (const KeySpec& k : s->keys) {
    const std::string allowed = allowed_text(k);
    out += fmt::format("| `{}` | {} | {} | {} | {} | {} |\n", k.key, type_text(k),
                       k.unit.empty() ? "-" : std::string(k.unit), cell(default_text(k)),
                       cell(allowed), k.meaning);
  }
  return out;
}

nlohmann::ordered_json scene_json(const Scene& scene) {
  nlohmann::ordered_json j;
  j["file"] = scene.path.string();
  j["overrides"] = scene.overrides;
  for (const SectionSpec& s : sections()) {
    if (s.name.empty()) {
      for (const KeySpec& k : s.keys) j[std::string(k.key)] = to_json(k.field.get(scene));
      continue;
    }
    nlohmann::ordered_json& section = j[std::string(s.name)];
    section = nlohmann::ordered_json::object();
    for (const KeySpec& k : s.keys) section[std::string(k.key)] = to_json(k.field.get(scene));
  }
  return j;
}

namespace {

std::string identity_of(nlohmann::ordered_json scene) {
  scene.erase("file");
  scene.erase("overrides");
  scene.erase("render");  // pictures of a run do not change its results
  scene.erase("movie");
  if (scene.contains("output") && scene["output"].is_object())
    // How a run is watched and bounded, not what it computes.
    for (const char* key : {"checkpoint_every", "log_every", "max_disk_gb", "max_memory_gb"})
      scene["output"].erase(key);
  return scene.dump();
}

}  // namespace

std::string scene_identity(const Scene& scene) {
  return identity_of(scene_json(scene));
}

std::optional<std::string> stored_scene_identity(const std::filesystem::path& summary_json) {
  std::ifstream in(summary_json);
  if (!in) return std::nullopt;
  try {
    const auto j = nlohmann::ordered_json::parse(in);
    if (!j.contains("scene") || !j["scene"].is_object()) return std::nullopt;
    return identity_of(j["scene"]);
  } catch (const nlohmann::ordered_json::exception&) {
    return std::nullopt;
  }
}

}  // namespace gpf::schema
