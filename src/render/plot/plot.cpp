#include "render/plot/plot.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>

#include "render/plot/plot_font.hpp"

namespace gpf::render {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

int scaled(int height, double fraction, int lo, int hi) {
  return std::clamp(static_cast<int>(std::lround(height * fraction)), lo, hi);
}

// Widens an empty or one-value range around its value (see axis_range).
void widen(AxisScale scale, double& lo, double& hi) {
  if (hi > lo) return;
  const double v = 0.5 * (lo + hi);
  if (scale == AxisScale::log10) {
    lo = v / 10, hi = v * 10;
  } else if (v == 0) {
    lo = -1, hi = 1;
  } else {
    lo = v - 0.1 * std::fabs(v), hi = v + 0.1 * std::fabs(v);
  }
}
}  // namespace

// --- styles ------------------------------------------------------------------------------------

PlotStyle PlotStyle::paper(int height) {
  PlotStyle s;
  s.tick_px = scaled(height, 0.030, 9, 64);
  s.label_px = s.tick_px * 115 / 100;
  s.title_px = s.tick_px * 120 / 100;
  s.legend_px = s.tick_px * 90 / 100;
  s.axes_px = std::max(1.0, height / 600.0);
  s.tick_length = scaled(height, 0.012, 3, 30);
  s.padding = scaled(height, 0.018, 3, 40);
  return s;
}

PlotStyle PlotStyle::overlay(int frame_height) {
  PlotStyle s;
  s.tick_px = std::max(kOverlayMinTextPx,
                       static_cast<int>(std::lround(frame_height * kOverlayTextFraction)));
  s.label_px = s.tick_px * 105 / 100;
  s.title_px = s.tick_px * 110 / 100;
  s.legend_px = s.tick_px * 90 / 100;
  s.min_legend_px = kOverlayMinTextPx * 9 / 10;
  s.axes_px = std::max(1.0, frame_height / 800.0);
  s.tick_length = scaled(frame_height, 0.005, 3, 30);
  s.padding = scaled(frame_height, 0.0075, 3, 40);
  s.background = {16, 16, 20, 170};
  s.axes = {215, 215, 220, 255};
  s.text = {235, 235, 235, 255};
  s.legend_fill = {16, 16, 20, 160};
  return s;
}

double paper_unit_px(int height) {
  return std::max(1.0, height / 500.0);
}

Series paper_series(int index, int height) {
  Series s;
  s.colour = series_colour(index);
  s.marker = series_marker(index);
  s.line_px = 1.6 * paper_unit_px(height);
  s.marker_px = 7 * paper_unit_px(height);
  s.dash_px = 10 * paper_unit_px(height);
  return s;
}

Series paper_reference(const std::string& label, Rgba8 colour, int height, bool thin) {
  Series s;
  s.label = label;
  s.colour = colour;
  s.line = LineStyle::dashed;
  s.line_px = (thin ? 1.0 : 1.6) * paper_unit_px(height);
  s.dash_px = (thin ? 8 : 10) * paper_unit_px(height);
  return s;
}

// --- ticks -------------------------------------------------------------------------------------

Ticks linear_ticks(double lo, double hi, int target) {
  Ticks t;
  widen(AxisScale::linear, lo, hi);
  t.major = nice_ticks(lo, hi, std::max(target, 1), &t.step);
  for (double v : t.major) t.labels.push_back(tick_label(v, t.step));
  return t;
}

Ticks log_ticks(double lo, double hi) {
  Ticks t;
  if (!(lo > 0) || !std::isfinite(lo) || !std::isfinite(hi)) return t;
  widen(AxisScale::log10, lo, hi);
  // A hair of tolerance so that an end that is itself a decade gets its tick.
  const double l0 = std::log10(lo) - 1e-9, l1 = std::log10(hi) + 1e-9;
  const int e0 = static_cast<int>(std::ceil(l0)), e1 = static_cast<int>(std::floor(l1));
  const int decades = e1 - e0 + 1;
  // Over less than about two and a half decades, decades alone would label only two or three
  // ticks: 1, 2 and 5 times each decade are labelled instead (below).
  if (decades >= 2 && l1 - l0 >= 2.5) {
    int every = 1;
    for (int k : {1, 2, 5, 10, 20, 50, 100})
      if (decades / k <= 7) {
        every = k;
        break;
      }
    t.step = every;
    for (int e = e0; e <= e1; ++e) {
      // Floor modulo, so that negative exponents are picked like positive ones.
      if (((e % every) + every) % every == 0) {
        t.major.push_back(std::pow(10.0, e));
        t.labels.push_back(decade_label(e));
      } else {
        t.minor.push_back(std::pow(10.0, e));
      }
    }
    if (every == 1)
      for (int e = e0 - 1; e <= e1; ++e)
        for (int m = 2; m <= 9; ++m) {
          const double v = m * std::pow(10.0, e);
          if (std::log10(v) >= l0 && std::log10(v) <= l1) t.minor.push_back(v);
        }
    return t;
  }
  for (int e = e0 - 1; e <= e1; ++e)
    for (int m = 1; m <= 9; ++m) {
      const double v = m * std::pow(10.0, e);
      if (std::log10(v) < l0 || std::log10(v) > l1) continue;
      if (m == 1 || m == 2 || m == 5) {
        t.major.push_back(v);
        t.labels.push_back(tick_label(v, std::pow(10.0, e)));
      } else {
        t.minor.push_back(v);
      }
    }
  if (t.major.size() >= 3) return t;
  Ticks linear = linear_ticks(lo, hi, 4);
  linear.step = 0;
  return linear;
}

// --- ranges and mapping ------------------------------------------------------------------------

AxisRange axis_range(const Axis& axis, const std::vector<Series>& series, bool is_y) {
  const bool log = axis.scale == AxisScale::log10;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  const auto take = [&](double v) {
    if (!std::isfinite(v) || (log && !(v > 0))) return;
    lo = std::min(lo, v), hi = std::max(hi, v);
  };
  for (const Series& s : series) {
    const std::vector<double>& values = is_y ? s.y : s.x;
    for (std::size_t i = 0; i < values.size(); ++i) {
      take(values[i]);
      if (is_y && i < s.y_err.size() && std::isfinite(s.y_err[i])) {
        take(values[i] + s.y_err[i]);
        take(values[i] - s.y_err[i]);
      }
    }
  }
  if (!(hi >= lo)) lo = hi = log ? 1.0 : 0.0;  // no data at all
  if (log) {
    lo = std::pow(10.0, std::floor(std::log10(lo) + 1e-9));
    hi = std::pow(10.0, std::ceil(std::log10(hi) - 1e-9));
  } else {
    // Room beyond the data at the free ends, in proportion to the span shown (a fixed lo = 0 under
    // values near 0.7 leaves room above 0.7 too).
    const double l = axis.lo.value_or(lo), h = axis.hi.value_or(hi);
    if (h > l) {
      if (!axis.lo) lo = l - 0.04 * (h - l);
      if (!axis.hi) hi = h + 0.04 * (h - l);
    }
  }
  AxisRange r{axis.lo.value_or(lo), axis.hi.value_or(hi)};
  if (log) {
    if (!(r.lo > 0)) r.lo = lo;
    if (!(r.hi > 0)) r.hi = hi;
  }
  if (!(r.hi > r.lo)) {
    // A fixed end beyond the data's other end, or a single value: keep the fixed end if there
    // is one and widen around it.
    if (axis.lo && !axis.hi) {
      r.hi = r.lo;
    } else if (axis.hi && !axis.lo) {
      r.lo = r.hi;
    }
    widen(axis.scale, r.lo, r.hi);
    if (axis.lo && !axis.hi) r.lo = *axis.lo;
    if (axis.hi && !axis.lo) r.hi = *axis.hi;
  }
  return r;
}

double AxisMap::to_pixel(double v) const {
  double t;
  if (scale == AxisScale::log10) {
    if (!(v > 0)) return kNaN;
    t = (std::log10(v) - std::log10(lo)) / (std::log10(hi) - std::log10(lo));
  } else {
    t = (v - lo) / (hi - lo);
  }
  return p0 + t * (p1 - p0);
}

double AxisMap::from_pixel(double p) const {
  const double t = (p - p0) / (p1 - p0);
  if (scale == AxisScale::log10)
    return std::pow(10.0, std::log10(lo) + t * (std::log10(hi) - std::log10(lo)));
  return lo + t * (hi - lo);
}

// --- what the data cover -----------------------------------------------------------------------

namespace {

// Whether segment (x0, y0)-(x1, y1) meets the rectangle [l, r] x [t, b] (Liang-Barsky).
bool segment_meets(double x0, double y0, double x1, double y1, double l, double t, double r,
                   double b) {
  double u0 = 0, u1 = 1;
  const double dx = x1 - x0, dy = y1 - y0;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {x0 - l, r - x0, y0 - t, b - y0};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0) {
      if (q[i] < 0) return false;
      continue;
    }
    const double u = q[i] / p[i];
    if (p[i] < 0) {
      u0 = std::max(u0, u);
    } else {
      u1 = std::min(u1, u);
    }
    if (u0 > u1) return false;
  }
  return true;
}

// Whether a convex quad meets a rectangle: no separating axis among the rectangle's two and the
// quad's four edge normals.
bool quad_meets(const std::array<double, 8>& q, double l, double t, double r, double b) {
  const double rect[8] = {l, t, r, t, r, b, l, b};
  const auto separated = [&](double nx, double ny) {
    double a0 = std::numeric_limits<double>::infinity(), a1 = -a0, b0 = a0, b1 = -a0;
    for (int i = 0; i < 4; ++i) {
      const double pa = q[2 * i] * nx + q[2 * i + 1] * ny;
      const double pb = rect[2 * i] * nx + rect[2 * i + 1] * ny;
      a0 = std::min(a0, pa), a1 = std::max(a1, pa), b0 = std::min(b0, pb), b1 = std::max(b1, pb);
    }
    return a1 < b0 || b1 < a0;
  };
  if (separated(1, 0) || separated(0, 1)) return false;
  for (int i = 0; i < 4; ++i) {
    const int j = (i + 1) % 4;
    if (separated(-(q[2 * j + 1] - q[2 * i + 1]), q[2 * j] - q[2 * i])) return false;
  }
  return true;
}

}  // namespace

std::size_t Footprint::overlaps(double x, double y, double w, double h) const {
  std::size_t n = 0;
  for (const Segment& s : segments) {
    const double e = s.half_width;
    n += segment_meets(s.x0, s.y0, s.x1, s.y1, x - e, y - e, x + w + e, y + h + e);
  }
  for (const auto& q : quads) n += quad_meets(q, x, y, x + w, y + h);
  if (image)
    n += x <= image->x + image->width && image->x <= x + w && y <= image->y + image->height &&
         image->y <= y + h;
  return n;
}

Footprint data_footprint(const PlotSpec& spec, const AxisMap& X, const AxisMap& Y,
                         const Viewport& frame) {
  Footprint f;
  if (spec.image) f.image = frame;
  for (const Series& s : spec.series) {
    const std::size_t n = s.y.size();
    const auto centre = [&](std::size_t i) {
      return s.steps ? (i + 1 < s.x.size() ? 0.5 * (s.x[i] + s.x[i + 1]) : kNaN)
                     : (i < s.x.size() ? s.x[i] : kNaN);
    };
    if (s.line != LineStyle::none) {
      double px = kNaN, py = kNaN;
      const auto to = [&](double x, double y) {
        if (std::isfinite(px + py + x + y)) f.segments.push_back({px, py, x, y, 0.5 * s.line_px});
        px = x, py = y;
      };
      for (std::size_t i = 0; i < n; ++i) {
        if (s.steps) {
          if (i + 1 >= s.x.size()) break;
          const double yy = Y.to_pixel(s.y[i]);
          to(X.to_pixel(s.x[i]), yy);
          to(X.to_pixel(s.x[i + 1]), yy);
        } else if (i < s.x.size()) {
          to(X.to_pixel(s.x[i]), Y.to_pixel(s.y[i]));
        }
      }
    }
    const double cap = 0.5 * std::max(s.marker_px, 4.0 * s.line_px);
    std::array<double, 4> last{kNaN, kNaN, kNaN, kNaN};  // x, lo, hi of the band's last point
    for (std::size_t i = 0; i < n; ++i) {
      const double px = X.to_pixel(centre(i)), py = Y.to_pixel(s.y[i]);
      if (!std::isfinite(px + py)) {
        last[0] = kNaN;
        continue;
      }
      if (s.marker != Marker::none) f.segments.push_back({px, py, px, py, 0.5 * s.marker_px});
      if (i >= s.y_err.size() || !(s.y_err[i] > 0)) {
        last[0] = kNaN;
        continue;
      }
      double lo = Y.to_pixel(s.y[i] - s.y_err[i]);
      const double hi = Y.to_pixel(s.y[i] + s.y_err[i]);
      if (!std::isfinite(lo)) lo = frame.y + frame.height + cap;  // below a log axis
      if (s.errors == ErrorStyle::bars) {
        f.segments.push_back({px, lo, px, hi, cap});
      } else {
        if (std::isfinite(last[0]))
          f.quads.push_back({last[0], last[1], px, lo, px, hi, last[0], last[2]});
        last = {px, lo, hi, 0};
      }
    }
  }
  return f;
}

// --- layout ------------------------------------------------------------------------------------

namespace {

int max_width(PlotFont& font, const std::vector<std::string>& labels, int px) {
  int w = 0;
  for (const std::string& s : labels) w = std::max(w, font.measure(s, px).width);
  return w;
}

// Gaps between a tick label and the box, and between the labels and the axis label.
int label_gap(const PlotStyle& s) {
  return std::max(2, s.tick_px * 2 / 5);
}

// Whether neighbouring labels of ticks along an axis keep clear of each other: along x their
// widths plus a gap, along y a line of text.
bool labels_clear(const Ticks& t, const AxisMap& m, bool vertical, PlotFont& font,
                  const PlotStyle& s) {
  for (std::size_t i = 1; i < t.major.size(); ++i) {
    const double d = std::fabs(m.to_pixel(t.major[i]) - m.to_pixel(t.major[i - 1]));
    const double need =
        vertical
            ? 1.15 * s.tick_px
            : 0.5 * (font.width(t.labels[i], s.tick_px) + font.width(t.labels[i - 1], s.tick_px)) +
                  label_gap(s);
    if (d < need) return false;
  }
  return true;
}

// The ticks of an axis whose labels keep clear of each other: fewer round values on a linear
// axis, every k-th label of a log one (the others become minor ticks), keeping 1 (10⁰) if it
// is there.
Ticks fitting_ticks(const Axis& axis, const AxisRange& r, const AxisMap& m, bool vertical,
                    PlotFont& font, const PlotStyle& s) {
  if (axis.scale == AxisScale::linear) {
    Ticks t;
    for (int target = axis.ticks;; --target) {
      t = linear_ticks(r.lo, r.hi, target);
      if (target <= 2 || labels_clear(t, m, vertical, font, s)) return t;
    }
  }
  const Ticks all = log_ticks(r.lo, r.hi);
  if (all.major.size() < 3 || labels_clear(all, m, vertical, font, s)) return all;
  for (int k : {2, 3, 5, 10, 20, 50}) {
    std::size_t anchor = 0;
    for (std::size_t i = 0; i < all.major.size(); ++i)
      if (std::fabs(all.major[i] - 1) < 1e-9) anchor = i % k;
    Ticks t;
    t.step = all.step * k;
    t.minor = all.minor;
    for (std::size_t i = 0; i < all.major.size(); ++i) {
      if (i % k == anchor) {
        t.major.push_back(all.major[i]);
        t.labels.push_back(all.labels[i]);
      } else {
        t.minor.push_back(all.major[i]);
      }
    }
    if (t.major.size() <= 2 || labels_clear(t, m, vertical, font, s)) return t;
  }
  return all;
}

void set_maps(PlotLayout& L, const AxisScale xs, const AxisRange& xr, const AxisScale ys,
              const AxisRange& yr) {
  L.x = {xs, xr.lo, xr.hi, double(L.frame.x), double(L.frame.x + L.frame.width)};
  L.y = {ys, yr.lo, yr.hi, double(L.frame.y + L.frame.height), double(L.frame.y)};
}

// The title at the style's size, or smaller to fit the panel, or cut (by whole UTF-8
// characters) and ended with an ellipsis if even 6 px is too wide.
void fit_title(PlotLayout& L, const std::string& title, const PlotStyle& s, PlotFont& font) {
  L.title = title;
  L.title_px = s.title_px;
  if (title.empty()) return;
  const int room = L.panel.width - 2 * s.padding;
  int w = font.measure(title, L.title_px).width;
  while (w > room && L.title_px > 6)
    w = font.measure(title, L.title_px = std::max(6, L.title_px * 9 / 10)).width;
  const std::string ellipsis = "\u2026";
  while (w > room && !L.title.empty()) {
    if (L.title.ends_with(ellipsis)) L.title.resize(L.title.size() - ellipsis.size());
    while (!L.title.empty() && (static_cast<unsigned char>(L.title.back()) & 0xC0) == 0x80)
      L.title.pop_back();  // continuation bytes of the last character
    if (!L.title.empty()) L.title.pop_back();
    L.title += ellipsis;
    w = font.measure(L.title, L.title_px).width;
  }
}

}  // namespace

PlotLayout layout_plot(const PlotSpec& spec, const Viewport& panel, PlotFont& font) {
  const PlotStyle& s = spec.style;
  PlotLayout L;
  L.panel = panel;
  // A heatmap fills the box unless the axes are fixed otherwise.
  Axis x_axis = spec.x, y_axis = spec.y;
  if (spec.image) {
    if (!x_axis.lo) x_axis.lo = spec.image->x0;
    if (!x_axis.hi) x_axis.hi = spec.image->x1;
    if (!y_axis.lo) y_axis.lo = spec.image->y0;
    if (!y_axis.hi) y_axis.hi = spec.image->y1;
  }
  const AxisRange xr = axis_range(x_axis, spec.series, false);
  const AxisRange yr = axis_range(y_axis, spec.series, true);
  fit_title(L, spec.title, s, font);
  // The y labels before thinning set the left margin (thinning only drops labels).
  L.y_ticks = spec.y.scale == AxisScale::log10 ? log_ticks(yr.lo, yr.hi)
                                               : linear_ticks(yr.lo, yr.hi, spec.y.ticks);
  const int gap = label_gap(s);
  const int tick_h = s.tick_px * 12 / 10;
  const int label_h = s.label_px * 13 / 10;
  const int left = s.padding + (spec.y.label.empty() ? 0 : label_h + gap) +
                   max_width(font, L.y_ticks.labels, s.tick_px) + gap;
  const int top = s.padding + (L.title.empty() ? tick_h / 2 : L.title_px * 13 / 10 + gap);
  const int axis_bottom = gap + tick_h + (spec.x.label.empty() ? 0 : gap + label_h);
  // The colour bar, its ticks and its title below the x axis's label.
  const bool bar = spec.image && !spec.image->colorbar.empty();
  L.colorbar_style = {s.tick_px * 9 / 10, s.label_px * 9 / 10, s.text, bar && spec.image->log10};
  const int bar_h = std::max(6, s.tick_px * 7 / 10);
  const int bar_room = bar ? 2 * gap + bar_h + colorbar_extra_height(L.colorbar_style, bar_h) : 0;
  const int bottom = s.padding + axis_bottom + bar_room;
  // Room for half of the last x label, which is centred on the box's right edge.
  const int right = s.padding + s.tick_px;
  L.frame = {panel.x + left, panel.y + top, std::max(1, panel.width - left - right),
             std::max(1, panel.height - top - bottom)};
  set_maps(L, spec.x.scale, xr, spec.y.scale, yr);

  for (std::size_t i = 0; i < spec.series.size(); ++i)
    if (!spec.series[i].label.empty()) L.legend_entries.push_back(static_cast<int>(i));
  if (spec.legend != LegendPosition::none && !L.legend_entries.empty()) {
    const int inset = std::max(2, s.padding / 2) + s.tick_length;
    // Smaller type until the legend fits inside the box (long fit labels, small panels).
    for (L.legend_px = s.legend_px;;
         L.legend_px = std::max(s.min_legend_px, L.legend_px * 9 / 10)) {
      L.legend_row = L.legend_px * 14 / 10;
      L.legend_sample = L.legend_px * 24 / 10;
      int w = 0;
      for (int i : L.legend_entries)
        w = std::max(w, font.measure(spec.series[i].label, L.legend_px).width);
      const int pad = std::max(2, L.legend_px / 2);
      L.legend.width = pad + L.legend_sample + pad + w + pad;
      L.legend.height = pad + static_cast<int>(L.legend_entries.size()) * L.legend_row;
      const bool fits = L.legend.width <= L.frame.width - 2 * inset &&
                        L.legend.height <= L.frame.height - 2 * inset;
      if (fits || L.legend_px <= s.min_legend_px) break;
    }
    const auto place = [&](LegendPosition p) {
      const bool right_side = p == LegendPosition::top_right || p == LegendPosition::bottom_right;
      const bool top_side = p == LegendPosition::top_right || p == LegendPosition::top_left;
      Viewport v = L.legend;
      v.x = right_side ? L.frame.x + L.frame.width - inset - v.width : L.frame.x + inset;
      v.y = top_side ? L.frame.y + inset : L.frame.y + L.frame.height - inset - v.height;
      return v;
    };
    if (spec.legend != LegendPosition::automatic) {
      L.legend = place(spec.legend);
    } else {
      // A corner that hides nothing (with a little clearance), in this order of preference.
      const Footprint fp = data_footprint(spec, L.x, L.y, L.frame);
      const double clear = std::max(2, L.legend_px / 3);
      std::size_t best = std::numeric_limits<std::size_t>::max();
      Viewport best_v = L.legend;
      for (LegendPosition p : {LegendPosition::top_right, LegendPosition::top_left,
                               LegendPosition::bottom_right, LegendPosition::bottom_left}) {
        const Viewport v = place(p);
        const std::size_t hidden =
            fp.overlaps(v.x - clear, v.y - clear, v.width + 2 * clear, v.height + 2 * clear);
        if (hidden < best) best = hidden, best_v = v;
      }
      L.legend = best_v;
      if (best > 0) {
        // Outside: right of a narrower box, or above a shorter one, whichever leaves the larger
        // box, as long as that keeps 40 % of its area.
        const int panel_right = panel.x + panel.width - s.padding;
        const int right_w = panel_right - L.legend.width - gap - s.tick_px - L.frame.x;
        const int above = L.legend.height + gap + tick_h / 2;
        const int top_h = L.frame.height - above;
        const double area = double(L.frame.width) * L.frame.height;
        const double right_area = right_w > 0 ? double(right_w) * L.frame.height : 0;
        const double top_area =
            top_h > 0 && L.legend.width <= L.frame.width ? double(L.frame.width) * top_h : 0;
        if (std::max(right_area, top_area) >= 0.4 * area) {
          L.legend_outside = true;
          if (right_area >= top_area) {
            L.frame.width = right_w;
            L.legend.x = panel_right - L.legend.width;
            L.legend.y = L.frame.y;
          } else {
            L.legend.x = L.frame.x + L.frame.width - L.legend.width;
            L.legend.y = L.frame.y;
            L.frame.y += above;
            L.frame.height = top_h;
          }
        }
        set_maps(L, spec.x.scale, xr, spec.y.scale, yr);
      }
    }
  }
  L.y_ticks = fitting_ticks(spec.y, yr, L.y, true, font, s);
  L.x_ticks = fitting_ticks(spec.x, xr, L.x, false, font, s);
  if (bar) {
    const int w = std::max(1, L.frame.width * 3 / 5);
    L.colorbar = {L.frame.x + (L.frame.width - w) / 2,
                  L.frame.y + L.frame.height + axis_bottom + 2 * gap, w, bar_h};
  }
  return L;
}

std::vector<Viewport> grid_panels(int width, int height, int rows, int cols) {
  std::vector<Viewport> v;
  rows = std::max(rows, 1), cols = std::max(cols, 1);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const int x0 = width * c / cols, x1 = width * (c + 1) / cols;
      const int y0 = height * r / rows, y1 = height * (r + 1) / rows;
      v.push_back({x0, y0, x1 - x0, y1 - y0});
    }
  return v;
}

Rgba8 series_colour(int index) {
  // Okabe & Ito's palette without its yellow (unreadable on white), then black and grey.
  static constexpr Rgba8 kPalette[] = {
      {0, 114, 178, 255}, {213, 94, 0, 255},   {0, 158, 115, 255}, {204, 121, 167, 255},
      {230, 159, 0, 255}, {86, 180, 233, 255}, {0, 0, 0, 255},     {120, 120, 120, 255}};
  constexpr int n = sizeof(kPalette) / sizeof(kPalette[0]);
  return kPalette[((index % n) + n) % n];
}

Marker series_marker(int index) {
  static constexpr Marker kMarkers[] = {Marker::circle, Marker::square, Marker::diamond,
                                        Marker::open_circle, Marker::open_square};
  constexpr int n = sizeof(kMarkers) / sizeof(kMarkers[0]);
  return kMarkers[((index % n) + n) % n];
}

}  // namespace gpf::render
