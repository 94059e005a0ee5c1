#include "run/wave_pictures.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "common/units.hpp"
#include "render/output/png_writer.hpp"
#include "render/plot/plot_draw.hpp"
#include "render/plot/wave_plots.hpp"

namespace gpf {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Density waves need gravity (a flow), so their pictures speak of sqrt(g d).
const std::string kVelocityUnit = unit_names(true).velocity_display;

render::WaveFieldArrays arrays_of(const WaveBandRecord& b) {
  render::WaveFieldArrays f;
  f.rows = static_cast<int>(b.rows);
  f.columns = static_cast<int>(b.columns);
  f.nu = b.nu.data();
  f.dx = b.dx;
  f.t0 = b.time.empty() ? b.origin_time : b.time.front();
  // Rows are taken on the field's own clock, sample_every apart.
  f.dt = b.sample_every > 0                ? b.sample_every
         : b.time.size() > 1 && b.rows > 1 ? (b.time.back() - b.time.front()) / double(b.rows - 1)
                                           : 1.0;
  f.frame_velocity = b.frame_velocity;
  f.origin_time = b.origin_time;
  return f;
}

std::string prefixed(const std::string& prefix, const std::string& text) {
  return prefix.empty() ? text : fmt::format("{} \u2014 {}", prefix, text);
}
}  // namespace

SpacetimeFrame parse_spacetime_frame(const std::string& name) {
  if (name == "lab") return SpacetimeFrame::lab;
  if (name == "mean_flow") return SpacetimeFrame::mean_flow;
  if (name == "wave") return SpacetimeFrame::wave;
  if (name == "measured") return SpacetimeFrame::measured;
  throw std::invalid_argument(fmt::format(
      "\"{}\" is not a frame; allowed: \"lab\", \"mean_flow\", \"wave\" or \"measured\"", name));
}

std::optional<WaveAnalysis> read_wave_analysis(const H5mdReader& r, std::size_t band) {
  const std::string group = fmt::format("waves/band_{}/analysis/", band);
  const std::vector<std::string> stored = r.observables();
  if (std::find(stored.begin(), stored.end(), group + "k") == stored.end()) return std::nullopt;
  const auto values = [&](const char* name) { return r.read(group + name).values; };
  const auto scalar = [&](const char* name) {
    const std::vector<double> v = values(name);
    if (v.size() != 1)
      throw std::runtime_error(
          fmt::format("{}: /observables/{}{} is not one value", r.path().string(), group, name));
    return v.front();
  };
  WaveAnalysis a;
  a.k = values("k");
  a.S = values("S");
  a.S_noise = values("S_noise");
  a.S_over_noise = values("S_over_noise");
  a.omega = values("omega");
  a.power = values("power");
  if (a.S_over_noise.size() != a.k.size() || a.power.size() != a.k.size() * a.omega.size())
    throw std::runtime_error(
        fmt::format("{}: /observables/{}: k, S_over_noise, omega and power "
                    "do not fit together",
                    r.path().string(), group));
  a.frame_velocity = scalar("frame_velocity");
  a.mean_count = scalar("mean_count");
  a.mean_nu = scalar("mean_nu");
  a.S_max_over_noise = scalar("S_max_over_noise");
  a.S_max_wavelength = scalar("S_max_wavelength");
  a.wavelength = scalar("wavelength");
  a.phase_speed = scalar("phase_speed");
  a.phase_speed_err = scalar("phase_speed_err");
  a.omega_peak = scalar("omega_peak");
  a.power_fraction = scalar("power_fraction");
  a.mean_flow = scalar("mean_flow");
  a.mean_flow_err = scalar("mean_flow_err");
  a.kinematic_speed = scalar("kinematic_speed");
  a.kinematic_speed_err = scalar("kinematic_speed_err");
  // The verdict, where the file has one (a code of WaveClass); files without it carry no
  // verdict, and their phase speed is drawn as the dominant mode's drift it always was.
  if (std::find(stored.begin(), stored.end(), group + "class") != stored.end()) {
    const double code = scalar("class");
    if (!(code >= 0 && code <= double(int(WaveClass::travelling)) && code == std::floor(code)))
      throw std::runtime_error(fmt::format("{}: /observables/{}class = {} is not a class",
                                           r.path().string(), group, code));
    a.wave_class = WaveClass(int(code));
    a.coherence = scalar("coherence");
  } else {
    a.wave_class = WaveClass::travelling;
  }
  // The file keeps the dominant mode's wavelength, not its index: the k it belongs to.
  a.mode = -1;
  if (std::isfinite(a.wavelength) && a.wavelength > 0) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < a.k.size(); ++i) {
      const double d = std::fabs(a.k[i] - 2 * std::numbers::pi / a.wavelength);
      if (d < best) best = d, a.mode = static_cast<int>(i);
    }
  }
  a.blocks = 0;
  a.block_rows = static_cast<int>(a.omega.size());
  return a;
}

double band_mean_flow(const WaveBandRecord& b, const WaveAnalysis* a) {
  if (a && std::isfinite(a->mean_flow)) return a->mean_flow;
  double j = 0, nu = 0;
  for (std::size_t i = 0; i < b.nu.size() && i < b.j.size(); ++i) j += b.j[i], nu += b.nu[i];
  return nu > 0 ? j / nu : b.frame_velocity;
}

// X(t_r) - the band's lab displacement since the field's origin, from each row's mean flow
// U_r = sum j / sum nu (trapezoids between rows; the mean flow of row 0 before it).
std::vector<double> band_displacement(const WaveBandRecord& b, double dt, double t0) {
  const std::size_t C = b.columns;
  std::vector<double> X(b.rows);
  double last = 0;
  for (std::size_t r = 0; r < b.rows; ++r) {
    double j = 0, nu = 0;
    for (std::size_t i = 0; i < C; ++i) j += b.j[r * C + i], nu += b.nu[r * C + i];
    const double U = nu > 0 ? j / nu : b.frame_velocity;
    X[r] = r == 0 ? U * (t0 - b.origin_time) : X[r - 1] + 0.5 * (last + U) * dt;
    last = U;
  }
  return X;
}

std::string band_name(const WaveBandRecord& b) {
  return b.bin_lo == b.bin_hi ? fmt::format("bin {}", b.bin_lo)
                              : fmt::format("bins {}\u2013{}", b.bin_lo, b.bin_hi);
}

render::PlotSpec wave_spacetime_spec(const WaveBandRecord& band, const WaveAnalysis* a,
                                     SpacetimeFrame frame, const std::string& prefix, int height) {
  const render::WaveFieldArrays f = arrays_of(band);
  render::SpacetimeFigure fig;
  fig.velocity_unit = kVelocityUnit;
  // A phase speed only where the verdict is a travelling wave: elsewhere it measures nothing.
  if (a && a->wave_class == WaveClass::travelling)
    fig.phase_speed = a->phase_speed, fig.phase_speed_err = a->phase_speed_err;
  std::string frame_text;
  switch (frame) {
    case SpacetimeFrame::lab:
      fig.velocity = 0;
      fig.x_label = std::string("x");  // (a temporary: GCC 12 warns falsely on = "x")
      frame_text = std::string("lab frame");
      break;
    case SpacetimeFrame::mean_flow:
      fig.velocity = band_mean_flow(band, a);
      fig.x_label = std::string("x \u2212 U t");
      frame_text = fmt::format("mean-flow frame, U = {:.3g} {}", fig.velocity, kVelocityUnit);
      break;
    case SpacetimeFrame::wave:
      if (!std::isfinite(fig.phase_speed))
        throw std::invalid_argument(fmt::format(
            "{} has no measured phase speed to draw the waves' frame from", band_name(band)));
      fig.velocity = fig.phase_speed;
      fig.x_label = std::string("x \u2212 c t");
      frame_text = fmt::format("waves' frame, c = {:.3g} {}", fig.velocity, kVelocityUnit);
      break;
    case SpacetimeFrame::measured:
      fig.displacement = band_displacement(band, f.dt, f.t0);
      fig.velocity = band_mean_flow(band, a);
      fig.x_label = std::string("x \u2212 X(t)");
      frame_text = std::string("frame of its measured mean flow X(t)");
      break;
  }
  fig.frame_name = frame_text;
  fig.title = prefixed(prefix, fmt::format("\u03bd(x, t) of {}, {}", band_name(band), frame_text));
  return render::spacetime_plot(f, fig, height);
}

render::PlotSpec wave_structure_spec(const WaveBandRecord& band, const WaveAnalysis& a,
                                     const std::string& prefix, int height) {
  return render::structure_plot(
      a.k, a.S_over_noise, a.mode,
      prefixed(prefix, fmt::format("static structure factor of {}", band_name(band))), height);
}

render::PlotSpec wave_spectrum_spec(const WaveBandRecord& band, const WaveAnalysis& a,
                                    const std::string& prefix, int height) {
  render::SpectrumFigure fig;
  fig.k = a.k;
  fig.omega = a.omega;
  fig.power = a.power;
  fig.frame_velocity = a.frame_velocity;
  fig.S_over_noise = a.S_over_noise;
  fig.phase_speed = a.phase_speed;
  fig.kinematic_speed = a.kinematic_speed;
  fig.velocity_unit = kVelocityUnit;
  fig.title = prefixed(prefix, fmt::format("space-time spectrum of {}", band_name(band)));
  return render::spectrum_plot(fig, height);
}

std::optional<std::pair<double, double>> spacetime_colour_range(const Scene& scene) {
  if (scene.render.spacetime_range_auto) return std::nullopt;
  return std::pair(scene.render.spacetime_range_lo, scene.render.spacetime_range_hi);
}

void write_wave_spacetime(const WaveBandRecord& band, const WaveAnalysis& analysis,
                          const std::filesystem::path& png, int width, int height,
                          std::optional<std::pair<double, double>> range) {
  render::PlotSpec spec =
      wave_spacetime_spec(band, &analysis, SpacetimeFrame::measured, "", height);
  if (range && spec.image) std::tie(spec.image->lo, spec.image->hi) = *range;
  render::write_png(png, render::render_plot(spec, width, height));
}

void write_wave_spacetime(const WaveBandRecord& band, const WaveAnalysis& analysis,
                          const std::filesystem::path& png, const Scene& scene) {
  write_wave_spacetime(band, analysis, png, scene.render.frame.width, scene.render.frame.height,
                       spacetime_colour_range(scene));
}

}  // namespace gpf
