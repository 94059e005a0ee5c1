#include "render/frame/spacetime.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "render/frame/colorbar.hpp"

namespace gpf::render {

namespace {
constexpr Rgba8 kBackground{24, 24, 28, 255};
constexpr Rgba8 kText{235, 235, 235, 255};

// Area of the part of a disk of radius r beyond a line at signed distance h from its centre.
double beyond(double h, double r) {
  if (h >= r) return 0;
  if (h <= -r) return std::numbers::pi * r * r;
  return r * r * std::acos(h / r) - h * std::sqrt(r * r - h * h);
}

int font_px(const SpacetimeDiagram::Style& s) {
  return std::clamp(s.height * 26 / 1000, 8, 120);
}
}  // namespace

std::vector<double> band_area_fraction(const FrameState& s, double y0, double y1, int columns,
                                       double x_offset) {
  constexpr double r = 0.5;
  std::vector<double> area(static_cast<std::size_t>(std::max(columns, 1)), 0.0);
  const double L = s.length, dx = L / columns;
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    if (!(s.y[i] >= y0 && s.y[i] < y1)) continue;
    double x = s.x[i] - x_offset;
    x -= L * std::floor(x / L);
    const long c0 = static_cast<long>(std::floor((x - r) / dx));
    const long c1 = static_cast<long>(std::floor((x + r) / dx));
    for (long c = c0; c <= c1; ++c) {
      const double a = beyond(c * dx - x, r) - beyond((c + 1) * dx - x, r);
      const long k = ((c % columns) + columns) % columns;  // the periodic image's column
      area[static_cast<std::size_t>(k)] += a;
    }
  }
  const double cell = dx * (y1 - y0);
  for (double& a : area) a /= cell;
  return area;
}

SpacetimeDiagram::SpacetimeDiagram(const SpacetimeOptions& o, double length, double width)
    : options_(o), length_(length), width_(width) {
  if (o.bins < 1 || o.bin_lo < 1 || o.bin_hi > o.bins || o.bin_lo > o.bin_hi)
    throw std::invalid_argument(fmt::format("space-time band [{}, {}] is not within bins 1 ... {}",
                                            o.bin_lo, o.bin_hi, o.bins));
  if (o.columns < 1) throw std::invalid_argument("space-time diagram needs at least one column");
}

void SpacetimeDiagram::add(const FrameState& s, double x_offset) {
  const double h = width_ / options_.bins;
  // The last bin includes y = W itself, as the statistics' bins do.
  const double y1 = options_.bin_hi == options_.bins ? std::nextafter(width_, 2 * width_ + 1)
                                                     : options_.bin_hi * h;
  const std::vector<double> row =
      band_area_fraction(s, (options_.bin_lo - 1) * h, y1, options_.columns, x_offset);
  // The band's height is its bins', not the nudged one.
  const double fix =
      (y1 - (options_.bin_lo - 1) * h) / ((options_.bin_hi - options_.bin_lo + 1) * h);
  for (double v : row) values_.push_back(v * fix);
  times_.push_back(s.time);
}

void SpacetimeDiagram::restore(std::vector<double> times, std::vector<double> values) {
  if (values.size() != times.size() * static_cast<std::size_t>(options_.columns))
    throw std::invalid_argument("space-time rows do not match the number of columns");
  times_ = std::move(times);
  values_ = std::move(values);
}

std::pair<double, double> SpacetimeDiagram::auto_range() const {
  if (values_.empty()) return {0, kClosePacking};
  double lo = percentile(values_, 0.01), hi = percentile(values_, 0.99);
  if (hi - lo < 0.02) {
    const double mid = 0.5 * (lo + hi);
    lo = mid - 0.01, hi = mid + 0.01;
  }
  return {lo, hi};
}

SpacetimeDiagram::Plot SpacetimeDiagram::plot_rect(const Style& st) {
  const int px = font_px(st);
  const int left = px * 5, right = px * 2;
  const int top = px * 3;
  // Below the plot: tick labels and axis title, then the colour bar with its ticks and title.
  const int bottom = px * 4 + std::max(6, st.height / 45) + px * 4;
  return {left, top, std::max(1, st.width - left - right), std::max(1, st.height - top - bottom)};
}

Image SpacetimeDiagram::draw(Font& font, const Colormap& map, const Style& st) const {
  Image img(st.width, st.height);
  fill_rect(img, {0, 0, st.width, st.height}, kBackground);
  const int px = font_px(st);
  const Plot p = plot_rect(st);
  const std::string title = fmt::format(
      "local area fraction \u03bd of bins {}\u2013{} (y = {:.3g} \u2013 {:.3g} d) against x and t",
      options_.bin_lo, options_.bin_hi, (options_.bin_lo - 1) * width_ / options_.bins,
      options_.bin_hi * width_ / options_.bins);
  const TextExtent te = font.measure(title, px);
  font.draw(img, (st.width - te.width) / 2, px * 2, title, px, kText);
  const std::size_t R = rows();
  const int C = options_.columns;
  if (R == 0) return img;

  // Data: each pixel the mean of the cells it covers (at least one), rows from the bottom up.
  for (int j = 0; j < p.height; ++j) {
    const std::size_t r0 = static_cast<std::size_t>(double(j) * R / p.height);
    const std::size_t r1 = std::max(r0 + 1, static_cast<std::size_t>(double(j + 1) * R / p.height));
    for (int i = 0; i < p.width; ++i) {
      const int c0 = static_cast<int>(double(i) * C / p.width);
      const int c1 = std::max(c0 + 1, static_cast<int>(double(i + 1) * C / p.width));
      double sum = 0;
      for (std::size_t r = r0; r < r1 && r < R; ++r)
        for (int c = c0; c < c1 && c < C; ++c) sum += value(r, c);
      const double v = sum / double((std::min(r1, R) - r0) * (std::min(c1, C) - c0));
      fill_rect(img, {p.x + i, p.y + p.height - 1 - j, 1, 1}, map.map8(v, st.lo, st.hi));
    }
  }
  // Axes: x in d over [0, L]; t over the rows, each row the interval around its time.
  const double t0 = times_.front(), t1 = times_.back();
  const double dt = R > 1 ? (t1 - t0) / double(R - 1) : 1.0;
  const double ta = t0 - 0.5 * dt, tb = t1 + 0.5 * dt;
  const int tick = std::max(3, px / 3), lw = std::max(1, px / 12);
  double step = 1;
  for (double v : nice_ticks(0, length_, 6, &step)) {
    const int x = p.x + static_cast<int>(std::lround(v / length_ * (p.width - 1)));
    fill_rect(img, {x - lw / 2, p.y + p.height, lw, tick}, kText);
    const std::string label = tick_label(v, step);
    const TextExtent e = font.measure(label, px);
    font.draw(img, x - e.width / 2, p.y + p.height + tick + e.ascent, label, px, kText);
  }
  const std::string xt = st.comoving ? "x \u2212 X(t)   [d]   (co-moving)" : "x   [d]";
  const TextExtent xe = font.measure(xt, px);
  font.draw(img, p.x + (p.width - xe.width) / 2, p.y + p.height + tick + px * 2 + xe.ascent, xt, px,
            kText);
  for (double v : nice_ticks(ta, tb, 6, &step)) {
    const int y =
        p.y + p.height - 1 - static_cast<int>(std::lround((v - ta) / (tb - ta) * (p.height - 1)));
    fill_rect(img, {p.x - tick, y - lw / 2, tick, lw}, kText);
    const std::string label = tick_label(v, step);
    const TextExtent e = font.measure(label, px);
    font.draw(img, p.x - tick - e.width - px / 4, y + (e.ascent - e.descent) / 2, label, px, kText);
  }
  const std::string yt = "t  [" + st.time_unit + "]";
  font.draw(img, px / 2, p.y - px / 2, yt, px, kText);
  // Colour bar under the axis title.
  const int bar_h = std::max(6, st.height / 45);
  const int bar_w = p.width * 3 / 5;
  const Viewport bar{p.x + (p.width - bar_w) / 2, p.y + p.height + tick + px * 3 + px / 2, bar_w,
                     bar_h};
  draw_colorbar(img, font, map, st.lo, st.hi, bar, "local area fraction \u03bd",
                {px * 9 / 10, px, kText});
  return img;
}

}  // namespace gpf::render
