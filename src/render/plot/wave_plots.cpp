#include "render/plot/wave_plots.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "render/frame/fields.hpp"  // percentile

namespace gpf::render {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// "2.65 ± 0.03" with as many decimals as the error needs (two significant digits of it), or
// three significant digits without an error.
std::string with_error(double v, double err) {
  if (!(std::isfinite(err) && err > 0)) return fmt::format("{:.3g}", v);
  const int decimals = std::clamp(1 - static_cast<int>(std::floor(std::log10(err))), 0, 8);
  return fmt::format("{:.{}f} \u00b1 {:.{}f}", v, decimals, err, decimals);
}

// A line drawn over an image: a light casing under a coloured dashed line, so that it reads on
// dark and bright colours alike; only the dashed one is in the legend.
void add_line_over_image(PlotSpec& p, std::vector<double> x, std::vector<double> y, Rgba8 colour,
                         const std::string& label, int height, double width = 2.2) {
  Series casing;
  casing.x = x;
  casing.y = y;
  casing.colour = {255, 255, 255, 200};
  casing.line = LineStyle::dashed;
  casing.line_px = (width + 2.3) * paper_unit_px(height);
  casing.dash_px = 14 * paper_unit_px(height);
  Series line = casing;
  line.label = label;
  line.colour = colour;
  line.line_px = width * paper_unit_px(height);
  // The same dash pattern on the same path: dashes of the casing frame the line's dashes.
  line.x = std::move(x);
  line.y = std::move(y);
  p.series.push_back(std::move(casing));
  p.series.push_back(std::move(line));
}

double cell_extent_lo(const WaveFieldArrays& f) {
  return f.t0 - 0.5 * f.dt;
}
double cell_extent_hi(const WaveFieldArrays& f) {
  return f.t0 + (f.rows - 0.5) * f.dt;
}

}  // namespace

namespace {

// Row r shifted by shift(r) columns (periodic, linear between neighbours).
template <class Shift>
std::vector<double> shifted_rows(const WaveFieldArrays& f, Shift shift_of) {
  const int C = f.columns;
  std::vector<double> out(static_cast<std::size_t>(f.rows) * static_cast<std::size_t>(C));
  if (C < 1) return out;
  for (int r = 0; r < f.rows; ++r) {
    // Display column m shows frame position x_f = x' - shift; in columns, reduced modulo C first
    // so that a long run's large shifts keep their fractional part exact.
    double shift = std::fmod(shift_of(r), C);
    if (shift < 0) shift += C;
    const double* row = f.nu + static_cast<std::size_t>(r) * C;
    double* o = out.data() + static_cast<std::size_t>(r) * C;
    for (int m = 0; m < C; ++m) {
      const double u = m - shift;  // source column (centre to centre)
      const double base = std::floor(u);
      const double w = u - base;
      long i0 = static_cast<long>(base) % C;
      if (i0 < 0) i0 += C;
      const long i1 = (i0 + 1) % C;
      o[m] = (1 - w) * row[i0] + w * row[i1];
    }
  }
  return out;
}

}  // namespace

std::vector<double> field_in_frame(const WaveFieldArrays& f, double velocity) {
  return shifted_rows(f, [&](int r) {
    const double t = f.t0 + r * f.dt;
    return (f.frame_velocity - velocity) * (t - f.origin_time) / f.dx;
  });
}

std::vector<double> field_in_frame(const WaveFieldArrays& f,
                                   const std::vector<double>& displacement) {
  return shifted_rows(f, [&](int r) {
    const double t = f.t0 + r * f.dt;
    return (f.frame_velocity * (t - f.origin_time) - displacement.at(std::size_t(r))) / f.dx;
  });
}

std::vector<PhaseLine> phase_speed_line(const WaveFieldArrays& f, const SpacetimeFigure& fig) {
  if (!std::isfinite(fig.phase_speed) || f.rows < 1 || f.columns < 1) return {};
  if (!fig.displacement.empty()) {
    // In a frame displaced by X(t): x = L/2 + c (t - t_m) - (X(t) - X(t_m)) from the middle row,
    // row by row, up and down until it leaves the channel (one pass, as the straight line).
    const double L = f.columns * f.dx;
    const int mid = f.rows / 2;
    const double tm = f.t0 + mid * f.dt, Xm = fig.displacement[std::size_t(mid)];
    const auto x_at = [&](int r) {
      return 0.5 * L + fig.phase_speed * (f.t0 + r * f.dt - tm) -
             (fig.displacement[std::size_t(r)] - Xm);
    };
    int lo = mid, hi = mid;
    while (lo > 0 && x_at(lo - 1) >= 0 && x_at(lo - 1) <= L) --lo;
    while (hi + 1 < f.rows && x_at(hi + 1) >= 0 && x_at(hi + 1) <= L) ++hi;
    std::vector<PhaseLine> out;
    for (int r = lo; r < hi; ++r)
      out.push_back({x_at(r), f.t0 + r * f.dt, x_at(r + 1), f.t0 + (r + 1) * f.dt});
    return out;
  }
  const double L = f.columns * f.dx;
  const double ta = cell_extent_lo(f), tb = cell_extent_hi(f);
  const double slope = fig.phase_speed - fig.velocity;  // d per unit time in the frame shown
  const double tm = 0.5 * (ta + tb);
  const double half = 0.5 * (tb - ta);
  // Through the centre of the picture, to the top and bottom or to the sides, whichever first.
  const double reach = std::fabs(slope) * half > 0.5 * L ? 0.5 * L / std::fabs(slope) : half;
  return {{0.5 * L - slope * reach, tm - reach, 0.5 * L + slope * reach, tm + reach}};
}

PlotSpec spacetime_plot(const WaveFieldArrays& f, const SpacetimeFigure& fig, int height) {
  PlotSpec p;
  p.style = PlotStyle::paper(height);
  p.title = fig.title.empty() ? "\u03bd(x, t) in the " + fig.frame_name : fig.title;
  const double L = f.columns * f.dx;
  p.x = {fig.x_label + "  [d]", AxisScale::linear, 0.0, L, 6};
  p.y.label = "t  [" + fig.time_unit + "]";
  Heatmap h;
  h.columns = f.columns;
  h.rows = f.rows;
  h.values = fig.displacement.empty() ? field_in_frame(f, fig.velocity)
                                      : field_in_frame(f, fig.displacement);
  h.x0 = 0, h.x1 = L;
  h.y0 = cell_extent_lo(f), h.y1 = cell_extent_hi(f);
  p.y.lo = h.y0, p.y.hi = h.y1;
  // As the frames' diagram: a few hot or empty cells must not wash out weak waves.
  if (!h.values.empty()) {
    // One selection each, not a sort: a long run's field has millions of cells.
    std::vector<double> v = h.values;
    const auto at = [&](double q) {
      const auto k = static_cast<std::ptrdiff_t>(q * double(v.size() - 1));
      std::nth_element(v.begin(), v.begin() + k, v.end());
      return v[static_cast<std::size_t>(k)];
    };
    h.lo = at(0.01), h.hi = at(0.99);
    if (h.hi - h.lo < 0.02) {
      const double mid = 0.5 * (h.lo + h.hi);
      h.lo = mid - 0.01, h.hi = mid + 0.01;
    }
  }
  h.colorbar = "area fraction \u03bd";
  p.image = std::move(h);
  // One line, of one segment or (in a displaced frame) of one per row.
  const std::vector<PhaseLine> line = phase_speed_line(f, fig);
  if (!line.empty()) {
    std::vector<double> xs{line.front().x0}, ts{line.front().t0};
    for (const PhaseLine& l : line) xs.push_back(l.x1), ts.push_back(l.t1);
    add_line_over_image(
        p, std::move(xs), std::move(ts), {213, 30, 30, 255},
        fmt::format("phase speed c = {} {}", with_error(fig.phase_speed, fig.phase_speed_err),
                    fig.velocity_unit),
        height);
  }
  p.legend = LegendPosition::automatic;  // outside the box: the field fills it
  return p;
}

PlotSpec structure_plot(const std::vector<double>& k, const std::vector<double>& S_over_noise,
                        int mode, const std::string& title, int height) {
  PlotSpec p;
  p.style = PlotStyle::paper(height);
  p.title = title;
  p.x = {"wavelength 2\u03c0/k  [d]", AxisScale::log10, std::nullopt, std::nullopt, 5};
  p.y = {"S(k) / S_noise(k)", AxisScale::log10, std::nullopt, std::nullopt, 5};
  Series s = paper_series(0, height);
  s.label = "S(k) / S_noise(k)";
  s.line_px = 1.0 * paper_unit_px(height);
  s.marker_px = 5 * paper_unit_px(height);
  double lmin = kNaN, lmax = kNaN;
  for (std::size_t i = 0; i < k.size() && i < S_over_noise.size(); ++i) {
    if (!(k[i] > 0)) continue;
    const double lambda = 2 * std::numbers::pi / k[i];
    s.x.push_back(lambda);
    s.y.push_back(S_over_noise[i] > 0 ? S_over_noise[i] : kNaN);
    lmin = std::isnan(lmin) ? lambda : std::min(lmin, lambda);
    lmax = std::isnan(lmax) ? lambda : std::max(lmax, lambda);
  }
  Series ref = paper_reference("uncorrelated disks", {90, 90, 90, 255}, height);
  if (std::isfinite(lmin)) {
    // Across the whole axis, which log axes widen to whole decades.
    ref.x = {std::pow(10.0, std::floor(std::log10(lmin))),
             std::pow(10.0, std::ceil(std::log10(lmax)))};
    ref.y = {1.0, 1.0};
  }
  // Room above the highest point for the mode's ring.
  double top = 0;
  for (double v : s.y)
    if (v > top) top = v;
  if (top > 0) p.y.hi = std::pow(10.0, std::ceil(std::log10(1.5 * std::max(top, 1.0))));
  p.series.push_back(std::move(ref));
  p.series.push_back(std::move(s));
  if (mode >= 0 && static_cast<std::size_t>(mode) < k.size() &&
      static_cast<std::size_t>(mode) < S_over_noise.size() && k[mode] > 0) {
    Series m;
    const double lambda = 2 * std::numbers::pi / k[mode];
    m.label = fmt::format("dominant mode: \u03bb = {:.4g} d", lambda);
    m.x = {lambda};
    m.y = {S_over_noise[mode]};
    m.colour = series_colour(1);
    m.line = LineStyle::none;
    m.marker = Marker::open_circle;
    m.marker_px = 18 * paper_unit_px(height);
    m.line_px = 2.5 * paper_unit_px(height);
    p.series.push_back(std::move(m));
  }
  p.legend = LegendPosition::automatic;
  return p;
}

PlotSpec spectrum_plot(const SpectrumFigure& fig, int height) {
  PlotSpec p;
  p.style = PlotStyle::paper(height);
  p.title = fig.title;
  p.x = {"k  [1/d]", AxisScale::linear, std::nullopt, std::nullopt, 6};
  p.y = {"\u03c9 (lab frame)  [" + fig.frequency_unit + "]", AxisScale::linear, std::nullopt,
         std::nullopt, 6};
  const int all_k = static_cast<int>(fig.k.size()), T = static_cast<int>(fig.omega.size());
  if (all_k < 1 || T < 2 || fig.power.size() != static_cast<std::size_t>(all_k) * T) return p;
  int nk = all_k;
  if (fig.S_over_noise.size() == fig.k.size()) {
    int last = 0;
    for (int n = 0; n < all_k; ++n)
      if (fig.S_over_noise[n] >= 2) last = n + 1;
    nk = std::clamp(static_cast<int>(std::ceil(1.5 * last)), std::min(8, all_k), all_k);
  }
  const double dw = fig.omega[1] - fig.omega[0];
  const double dk = nk > 1 ? fig.k[1] - fig.k[0] : fig.k[0];
  std::vector<int> shift(static_cast<std::size_t>(nk));
  for (int n = 0; n < nk; ++n)
    shift[n] = static_cast<int>(std::lround(fig.k[n] * fig.frame_velocity / dw));
  const int lo = *std::min_element(shift.begin(), shift.end());
  const int hi = *std::max_element(shift.begin(), shift.end());
  Heatmap h;
  h.columns = nk;
  h.rows = T + hi - lo;
  h.values.assign(static_cast<std::size_t>(h.columns) * h.rows, kNaN);
  for (int n = 0; n < nk; ++n)
    for (int i = 0; i < T; ++i)
      h.values[static_cast<std::size_t>(i + shift[n] - lo) * nk + n] =
          fig.power[static_cast<std::size_t>(n) * T + i];
  h.x0 = fig.k[0] - 0.5 * dk, h.x1 = fig.k[nk - 1] + 0.5 * dk;
  h.y0 = fig.omega[0] + (lo - 0.5) * dw, h.y1 = h.y0 + h.rows * dw;
  h.log10 = true;
  const auto shown_end = fig.power.begin() + static_cast<std::ptrdiff_t>(nk) * T;
  const double top = *std::max_element(fig.power.begin(), shown_end);
  std::vector<double> positive;
  for (auto it = fig.power.begin(); it != shown_end; ++it)
    if (*it > 0) positive.push_back(*it);
  h.hi = top > 0 ? std::log10(top) : 0;
  // Three decades, or down to the median (most bins hold only noise) if that is closer.
  h.lo = h.hi - 3;
  if (!positive.empty()) h.lo = std::max(h.lo, std::log10(percentile(positive, 0.5)));
  if (!(h.hi > h.lo)) h.lo = h.hi - 1;
  h.colorbar = "power P(k, \u03c9)";
  p.x.lo = 0, p.x.hi = h.x1;
  const double kmax = h.x1;
  // The frequencies shown: those of the lines and of every bin within two decades of the
  // largest, with a fifth of their span as margin, inside the data's range; the rest of the
  // range the sampling resolves is noise and would squeeze the waves into a thin ridge.
  double wlo = std::numeric_limits<double>::infinity(), whi = -wlo;
  for (double c : {fig.phase_speed, fig.kinematic_speed})
    if (std::isfinite(c))
      wlo = std::min({wlo, 0.0, c * kmax}), whi = std::max({whi, 0.0, c * kmax});
  for (int j = 0; j < h.rows; ++j)
    for (int n = 0; n < nk; ++n)
      if (h.values[static_cast<std::size_t>(j) * nk + n] >= std::pow(10.0, h.hi - 2)) {
        wlo = std::min(wlo, h.y0 + j * dw), whi = std::max(whi, h.y0 + (j + 1) * dw);
        break;
      }
  const double margin = std::max(0.2 * (whi - wlo), 3 * dw);
  p.y.lo = std::max(h.y0, wlo - margin), p.y.hi = std::min(h.y1, whi + margin);
  if (!(p.y.hi > *p.y.lo)) p.y.lo = h.y0, p.y.hi = h.y1;
  p.style.frame_fill = {225, 225, 225, 255};  // outside the sampled frequencies: no data
  p.image = std::move(h);
  if (std::isfinite(fig.phase_speed))
    add_line_over_image(
        p, {0, kmax}, {0, fig.phase_speed * kmax}, {213, 30, 30, 255},
        fmt::format("phase speed: \u03c9 = c k, c = {:.3g} {}", fig.phase_speed, fig.velocity_unit),
        height, 1.4);
  if (std::isfinite(fig.kinematic_speed))
    add_line_over_image(p, {0, kmax}, {0, fig.kinematic_speed * kmax}, {0, 90, 200, 255},
                        fmt::format("kinematic speed: \u03c9 = c_K k, c_K = {:.3g} {}",
                                    fig.kinematic_speed, fig.velocity_unit),
                        height, 1.4);
  p.legend = LegendPosition::automatic;  // outside the box: the spectrum fills it
  return p;
}

}  // namespace gpf::render
