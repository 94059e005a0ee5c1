#include "render/plot/plot_draw.hpp"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <stdexcept>

namespace gpf::render {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void set_colour(cairo_t* cr, Rgba8 c, double alpha = 1) {
  cairo_set_source_rgba(cr, c.r / 255.0, c.g / 255.0, c.b / 255.0, c.a / 255.0 * alpha);
}

void fill(cairo_t* cr, const Viewport& v, Rgba8 c) {
  if (c.a == 0 || v.width <= 0 || v.height <= 0) return;
  cairo_rectangle(cr, v.x, v.y, v.width, v.height);
  set_colour(cr, c);
  cairo_fill(cr);
}

// Puts a thin horizontal or vertical line on whole pixels: one of odd width (rounded) centred
// on a pixel centre, one of even width on a pixel edge. Unsnapped, a 1 px box line at an
// integer coordinate would be two half-grey pixel rows.
double snap(double c, double width) {
  const long w = std::lround(width);
  return w % 2 == 1 ? std::floor(c) + 0.5 : std::round(c);
}

// The outline of a rectangle's outermost pixels, lines of width w on whole pixels.
void box_path(cairo_t* cr, const Viewport& v, double w) {
  const double x0 = snap(v.x, w), x1 = snap(v.x + v.width - 1, w);
  const double y0 = snap(v.y, w), y1 = snap(v.y + v.height - 1, w);
  cairo_rectangle(cr, x0, y0, x1 - x0, y1 - y0);
}

using Surface = std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)>;

// A marker of diameter size centred at (x, y), filled, or an outline ring wide when open;
// squares and diamonds have the circle's area.
void marker(cairo_t* cr, Marker m, double x, double y, double size, double ring, Rgba8 c) {
  if (m == Marker::none) return;
  const bool open = m == Marker::open_circle || m == Marker::open_square;
  const double r = 0.5 * size - (open ? 0.5 * ring : 0);
  if (m == Marker::circle || m == Marker::open_circle) {
    cairo_new_sub_path(cr);
    cairo_arc(cr, x, y, std::max(r, 0.1), 0, 2 * 3.141592653589793);
  } else if (m == Marker::square || m == Marker::open_square) {
    const double h = r * 0.886;
    cairo_rectangle(cr, x - h, y - h, 2 * h, 2 * h);
  } else {
    const double h = r * 1.2533;
    cairo_move_to(cr, x, y - h);
    cairo_line_to(cr, x + h, y);
    cairo_line_to(cr, x, y + h);
    cairo_line_to(cr, x - h, y);
    cairo_close_path(cr);
  }
  set_colour(cr, c);
  if (open) {
    cairo_set_line_width(cr, ring);
    cairo_set_dash(cr, nullptr, 0, 0);
    cairo_stroke(cr);
  } else {
    cairo_fill(cr);
  }
}

void line_style(cairo_t* cr, const Series& s, double dash_px) {
  cairo_set_line_width(cr, s.line_px);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  if (s.line == LineStyle::dashed) {
    const double d = std::max(1.0, dash_px);
    const double pattern[2] = {d, 0.6 * d};
    cairo_set_dash(cr, pattern, 2, 0);
  } else {
    cairo_set_dash(cr, nullptr, 0, 0);
  }
  set_colour(cr, s.colour);
}

// The heatmap's cells as an image of the box's pixels: each pixel the mean of the cells whose
// centres it covers, or else the cell under its centre; no cell, transparent.
void draw_heatmap(cairo_t* cr, const Heatmap& h, const PlotLayout& L) {
  if (h.columns < 1 || h.rows < 1 ||
      h.values.size() != static_cast<std::size_t>(h.columns) * static_cast<std::size_t>(h.rows))
    return;
  const int w = L.frame.width, hh = L.frame.height;
  if (w <= 0 || hh <= 0) return;
  // The cells [first, last) each pixel averages along one axis, from the pixel's edges in data
  // units; none outside the grid.
  struct Span {
    int first = 0, last = 0;
  };
  const auto spans = [](int n, double lo, double hi, auto edge, int pixels) {
    std::vector<Span> out(static_cast<std::size_t>(pixels));
    for (int i = 0; i < pixels; ++i) {
      double a = (edge(i) - lo) / (hi - lo) * n, b = (edge(i + 1) - lo) / (hi - lo) * n;
      if (a > b) std::swap(a, b);
      const double centre = 0.5 * (a + b);
      if (!(centre >= 0 && centre < n)) continue;
      int first = std::max(0, static_cast<int>(std::ceil(a - 0.5)));
      int last = std::min(n, static_cast<int>(std::ceil(b - 0.5)));
      if (last <= first) first = static_cast<int>(centre), last = first + 1;
      out[static_cast<std::size_t>(i)] = {first, last};
    }
    return out;
  };
  const std::vector<Span> cols = spans(
      h.columns, h.x0, h.x1, [&](int i) { return L.x.from_pixel(L.frame.x + i); }, w);
  const std::vector<Span> rows = spans(
      h.rows, h.y0, h.y1, [&](int j) { return L.y.from_pixel(L.frame.y + j); }, hh);
  Surface surface(cairo_image_surface_create(CAIRO_FORMAT_ARGB32, w, hh), cairo_surface_destroy);
  cairo_surface_flush(surface.get());
  unsigned char* data = cairo_image_surface_get_data(surface.get());
  const int stride = cairo_image_surface_get_stride(surface.get());
  const auto colour_value = [&](double v) {
    if (!h.log10) return v;
    return v > 0 ? std::log10(v) : kNaN;
  };
  for (int j = 0; j < hh; ++j) {
    auto* row = reinterpret_cast<std::uint32_t*>(data + static_cast<std::size_t>(j) * stride);
    const Span r = rows[static_cast<std::size_t>(j)];
    for (int i = 0; i < w; ++i) {
      row[i] = 0;
      const Span c = cols[static_cast<std::size_t>(i)];
      if (r.last <= r.first || c.last <= c.first) continue;
      double sum = 0;
      int n = 0;
      for (int rr = r.first; rr < r.last; ++rr)
        for (int cc = c.first; cc < c.last; ++cc) {
          const double v = colour_value(h.values[static_cast<std::size_t>(rr) * h.columns + cc]);
          if (std::isfinite(v)) sum += v, ++n;
        }
      if (n == 0) continue;
      const Rgba8 col = h.map->map8(sum / n, h.lo, h.hi);
      row[i] = 0xFF000000u | std::uint32_t(col.r) << 16 | std::uint32_t(col.g) << 8 | col.b;
    }
  }
  cairo_surface_mark_dirty(surface.get());
  cairo_save(cr);
  cairo_set_source_surface(cr, surface.get(), L.frame.x, L.frame.y);
  cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_NEAREST);
  cairo_rectangle(cr, L.frame.x, L.frame.y, w, hh);
  cairo_fill(cr);
  cairo_restore(cr);
}

// The colour map from lo (left) to hi (right) filling bar exactly (column i has the colour of
// t = (i + 0.5) / width), ticks below it with their labels, the title below those.
void draw_colorbar(cairo_t* cr, PlotFont& font, const Colormap& map, double lo, double hi,
                   const Viewport& bar, const std::string& title, const ColorbarStyle& style) {
  if (bar.width <= 0 || bar.height <= 0) return;
  Surface strip(cairo_image_surface_create(CAIRO_FORMAT_RGB24, bar.width, 1),
                cairo_surface_destroy);
  cairo_surface_flush(strip.get());
  auto* px = reinterpret_cast<std::uint32_t*>(cairo_image_surface_get_data(strip.get()));
  for (int i = 0; i < bar.width; ++i) {
    const Rgba8 c = to_rgba8(map.at((i + 0.5) / bar.width));
    px[i] = 0xFF000000u | std::uint32_t(c.r) << 16 | std::uint32_t(c.g) << 8 | c.b;
  }
  cairo_surface_mark_dirty(strip.get());
  cairo_save(cr);
  cairo_translate(cr, bar.x, bar.y);
  cairo_scale(cr, 1, bar.height);
  cairo_set_source_surface(cr, strip.get(), 0, 0);
  cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_NEAREST);
  cairo_rectangle(cr, 0, 0, bar.width, 1);
  cairo_fill(cr);
  cairo_restore(cr);
  const BarTicks ticks = colorbar_ticks(lo, hi, style.decades);
  const int tl = colorbar_tick_length(bar.height);
  const int baseline = bar.y + bar.height + tl + font.measure("0", style.tick_px).ascent;
  for (std::size_t i = 0; i < ticks.at.size(); ++i) {
    const int x =
        bar.x + static_cast<int>(std::lround((ticks.at[i] - lo) / (hi - lo) * (bar.width - 1)));
    fill(cr,
         {x - std::max(1, bar.height / 24), bar.y + bar.height, std::max(2, bar.height / 12), tl},
         style.text);
    const TextExtent e = font.measure(ticks.labels[i], style.tick_px);
    font.draw(cr, x - e.width / 2, baseline, ticks.labels[i], style.tick_px, style.text);
  }
  const TextExtent te = font.measure(title, style.title_px);
  const int title_top = bar.y + bar.height + tl + style.tick_px * 13 / 10 + style.title_px / 3;
  font.draw(cr, bar.x + (bar.width - te.width) / 2, title_top + te.ascent, title, style.title_px,
            style.text);
}

// The image points of a series' line: through its points, or flat over each bin of a step
// histogram; NaN breaks it.
std::vector<std::array<double, 2>> line_points(const Series& s, const PlotLayout& L) {
  std::vector<std::array<double, 2>> pts;
  const std::size_t n = s.y.size();
  if (s.steps) {
    for (std::size_t i = 0; i < n && i + 1 < s.x.size(); ++i) {
      const double py = L.y.to_pixel(s.y[i]);
      if (!std::isfinite(py)) {  // a bin the axis cannot show (zero on a log axis)
        pts.push_back({kNaN, kNaN});
        continue;
      }
      pts.push_back({L.x.to_pixel(s.x[i]), py});
      pts.push_back({L.x.to_pixel(s.x[i + 1]), py});
    }
  } else {
    for (std::size_t i = 0; i < n && i < s.x.size(); ++i)
      pts.push_back({L.x.to_pixel(s.x[i]), L.y.to_pixel(s.y[i])});
  }
  return pts;
}

void draw_series(cairo_t* cr, const Series& s, const PlotLayout& L) {
  const std::size_t n = s.y.size();
  const auto x_at = [&](std::size_t i) {
    return s.steps ? (i + 1 < s.x.size() ? 0.5 * (s.x[i] + s.x[i + 1]) : kNaN)
                   : (i < s.x.size() ? s.x[i] : kNaN);
  };
  const auto has_error = [&](std::size_t i) {
    return i < s.y_err.size() && std::isfinite(s.y_err[i]) && s.y_err[i] > 0;
  };
  const double cap = 0.5 * std::max(s.marker_px, 4.0 * s.line_px);
  const auto lower = [&](std::size_t i) {
    const double lo = L.y.to_pixel(s.y[i] - s.y_err[i]);
    return std::isfinite(lo) ? lo : L.frame.y + L.frame.height + cap;  // below a log axis
  };
  // A band of +- y_err under the line: one polygon per run of points with errors.
  if (s.errors == ErrorStyle::band && !s.y_err.empty()) {
    std::vector<std::array<double, 3>> run;  // x, lo, hi in pixels
    const auto flush = [&] {
      if (run.size() >= 2) {
        cairo_move_to(cr, run[0][0], run[0][1]);
        for (std::size_t k = 1; k < run.size(); ++k) cairo_line_to(cr, run[k][0], run[k][1]);
        for (std::size_t k = run.size(); k-- > 0;) cairo_line_to(cr, run[k][0], run[k][2]);
        cairo_close_path(cr);
      }
      run.clear();
    };
    for (std::size_t i = 0; i < n; ++i) {
      const double px = L.x.to_pixel(x_at(i)), py = L.y.to_pixel(s.y[i]);
      if (!std::isfinite(px + py) || !has_error(i)) {
        flush();
        continue;
      }
      run.push_back({px, lower(i), L.y.to_pixel(s.y[i] + s.y_err[i])});
    }
    flush();
    set_colour(cr, s.colour, 0.25);
    cairo_fill(cr);
  }
  if (s.line != LineStyle::none) {
    bool open = false;
    for (const auto& p : line_points(s, L)) {
      if (!std::isfinite(p[0] + p[1])) {
        open = false;
        continue;
      }
      if (open) {
        cairo_line_to(cr, p[0], p[1]);
      } else {
        cairo_move_to(cr, p[0], p[1]);
        open = true;
      }
    }
    line_style(cr, s, s.dash_px);
    cairo_stroke(cr);
  }
  // Error bars and markers sit at the points (bin centres for histograms).
  if (s.errors == ErrorStyle::bars) {
    const double bar_w = std::max(1.0, 0.6 * s.line_px);
    for (std::size_t i = 0; i < n; ++i) {
      const double px = L.x.to_pixel(x_at(i)), py = L.y.to_pixel(s.y[i]);
      if (!std::isfinite(px + py) || !has_error(i)) continue;
      const double bx = snap(px, bar_w);
      const double lo = snap(lower(i), bar_w), hi = snap(L.y.to_pixel(s.y[i] + s.y_err[i]), bar_w);
      cairo_move_to(cr, bx, lo);
      cairo_line_to(cr, bx, hi);
      cairo_move_to(cr, bx - cap, lo);
      cairo_line_to(cr, bx + cap, lo);
      cairo_move_to(cr, bx - cap, hi);
      cairo_line_to(cr, bx + cap, hi);
    }
    cairo_set_line_width(cr, bar_w);
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);
    cairo_set_dash(cr, nullptr, 0, 0);
    set_colour(cr, s.colour);
    cairo_stroke(cr);
  }
  if (s.marker != Marker::none)
    for (std::size_t i = 0; i < n; ++i) {
      const double px = L.x.to_pixel(x_at(i)), py = L.y.to_pixel(s.y[i]);
      if (std::isfinite(px + py))
        marker(cr, s.marker, px, py, s.marker_px, std::max(1.0, s.line_px), s.colour);
    }
}

// Gaps between a tick label and the box, and between the labels and the axis label (as the
// layout reserved them).
int label_gap(const PlotStyle& s) {
  return std::max(2, s.tick_px * 2 / 5);
}

void draw_text(cairo_t* cr, PlotFont& font, const PlotSpec& spec, const PlotLayout& L) {
  const PlotStyle& s = spec.style;
  const int gap = label_gap(s);
  const TextExtent digit = font.measure("0", s.tick_px);
  // The visual middle of digits is about 0.36 em above the baseline (DejaVu: cap height 0.73).
  const double digit_mid = s.tick_px * 0.36;
  const int fy1 = L.frame.y + L.frame.height;
  for (std::size_t i = 0; i < L.x_ticks.major.size(); ++i) {
    const double px = L.x.to_pixel(L.x_ticks.major[i]);
    const double w = font.width(L.x_ticks.labels[i], s.tick_px);
    font.draw(cr, px - 0.5 * w, fy1 + gap + digit.ascent, L.x_ticks.labels[i], s.tick_px, s.text);
  }
  double widest = 0;
  for (const std::string& label : L.y_ticks.labels)
    widest = std::max(widest, font.width(label, s.tick_px));
  for (std::size_t i = 0; i < L.y_ticks.major.size(); ++i) {
    const double py = L.y.to_pixel(L.y_ticks.major[i]);
    const double w = font.width(L.y_ticks.labels[i], s.tick_px);
    font.draw(cr, L.frame.x - gap - w, py + digit_mid, L.y_ticks.labels[i], s.tick_px, s.text);
  }
  if (!spec.x.label.empty()) {
    const TextExtent e = font.measure(spec.x.label, s.label_px);
    const int baseline = fy1 + gap + s.tick_px * 12 / 10 + gap + e.ascent;
    font.draw(cr, L.frame.x + 0.5 * (L.frame.width - font.width(spec.x.label, s.label_px)),
              baseline, spec.x.label, s.label_px, s.text);
  }
  if (!spec.y.label.empty()) {
    // Turned to read upwards, centred on the box's height, left of the widest tick label; the
    // middle of its line (ascent and descent) on the column the layout reserved.
    const TextExtent e = font.measure(spec.y.label, s.label_px);
    const int label_h = s.label_px * 13 / 10;
    const double cx = L.frame.x - gap - widest - gap - 0.5 * label_h;
    const double w = font.width(spec.y.label, s.label_px);
    font.draw(cr, cx + 0.5 * (e.ascent - e.descent), L.frame.y + 0.5 * (L.frame.height + w),
              spec.y.label, s.label_px, s.text, PlotFont::kUpwards);
  }
  if (!L.title.empty()) {
    // Centred over the box, but kept inside the panel.
    const double w = font.width(L.title, L.title_px);
    const double x = std::clamp(
        L.frame.x + 0.5 * (L.frame.width - w), double(L.panel.x + s.padding),
        std::max(double(L.panel.x + s.padding), L.panel.x + L.panel.width - s.padding - w));
    font.draw(cr, x, L.panel.y + s.padding + font.measure(L.title, s.title_px).ascent, L.title,
              L.title_px, s.text);
  }
  if (spec.image && L.colorbar.width > 0)
    draw_colorbar(cr, font, *spec.image->map, spec.image->lo, spec.image->hi, L.colorbar,
                  spec.image->colorbar, L.colorbar_style);
  if (L.legend.width > 0) {
    const int pad = std::max(2, L.legend_px / 2);
    const double mid = L.legend_px * 0.36;
    for (std::size_t k = 0; k < L.legend_entries.size(); ++k) {
      const double cy = L.legend.y + pad / 2 + (k + 0.5) * L.legend_row;
      font.draw(cr, L.legend.x + pad + L.legend_sample + pad, cy + mid,
                spec.series[L.legend_entries[k]].label, L.legend_px, s.text);
    }
  }
}

}  // namespace

void draw_plot(cairo_t* cr, const PlotSpec& spec, const PlotLayout& L, PlotFont& font) {
  const PlotStyle& st = spec.style;
  cairo_save(cr);
  cairo_set_antialias(cr, CAIRO_ANTIALIAS_GRAY);
  fill(cr, L.panel, st.background);
  fill(cr, L.frame, st.frame_fill);
  if (spec.image) draw_heatmap(cr, *spec.image, L);

  // Data, clipped to the box.
  cairo_save(cr);
  cairo_rectangle(cr, L.frame.x, L.frame.y, L.frame.width, L.frame.height);
  cairo_clip(cr);
  for (const Series& s : spec.series) draw_series(cr, s, L);
  cairo_restore(cr);

  // Box and ticks on all four sides, inwards, on whole pixels.
  const double aw = st.axes_px, tl = st.tick_length;
  cairo_set_dash(cr, nullptr, 0, 0);
  cairo_set_line_width(cr, aw);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_MITER);
  set_colour(cr, st.axes);
  box_path(cr, L.frame, aw);
  cairo_stroke(cr);
  const double fx0 = snap(L.frame.x, aw), fx1 = snap(L.frame.x + L.frame.width - 1, aw);
  const double fy0 = snap(L.frame.y, aw), fy1 = snap(L.frame.y + L.frame.height - 1, aw);
  const auto tick = [&](double ax, double ay, double bx, double by) {
    cairo_move_to(cr, ax, ay);
    cairo_line_to(cr, bx, by);
  };
  const auto ticks_x = [&](const std::vector<double>& values, double len) {
    for (double t : values) {
      const double px = snap(L.x.to_pixel(t), aw);
      if (!(px >= fx0 - 1 && px <= fx1 + 1)) continue;
      tick(px, fy1, px, fy1 - len);
      tick(px, fy0, px, fy0 + len);
    }
  };
  const auto ticks_y = [&](const std::vector<double>& values, double len) {
    for (double t : values) {
      const double py = snap(L.y.to_pixel(t), aw);
      if (!(py >= fy0 - 1 && py <= fy1 + 1)) continue;
      tick(fx0, py, fx0 + len, py);
      tick(fx1, py, fx1 - len, py);
    }
  };
  ticks_x(L.x_ticks.major, tl);
  ticks_x(L.x_ticks.minor, 0.5 * tl);
  ticks_y(L.y_ticks.major, tl);
  ticks_y(L.y_ticks.minor, 0.5 * tl);
  cairo_stroke(cr);

  // Legend: box, then a sample of each entry's line and marker.
  if (L.legend.width > 0) {
    fill(cr, L.legend, st.legend_fill);
    const double bw = std::max(1.0, 0.7 * aw);
    cairo_set_line_width(cr, bw);
    set_colour(cr, st.axes);
    box_path(cr, L.legend, bw);
    cairo_stroke(cr);
    const int pad = std::max(2, L.legend_px / 2);
    for (std::size_t k = 0; k < L.legend_entries.size(); ++k) {
      const Series& s = spec.series[L.legend_entries[k]];
      const double cy = L.legend.y + pad / 2.0 + (k + 0.5) * L.legend_row;
      const double x0 = L.legend.x + pad, x1 = x0 + L.legend_sample;
      if (s.line != LineStyle::none) {
        cairo_move_to(cr, x0, cy);
        cairo_line_to(cr, x1, cy);
        line_style(cr, s, std::min(s.dash_px, L.legend_sample / 2.6));
        cairo_stroke(cr);
      }
      marker(cr, s.marker, 0.5 * (x0 + x1), cy, s.marker_px, std::max(1.0, s.line_px), s.colour);
    }
  }
  draw_text(cr, font, spec, L);
  cairo_restore(cr);
}

void draw_over_image(Image& image, const Viewport& region,
                     const std::function<void(cairo_t*)>& draw) {
  const int x0 = std::max(region.x, 0), x1 = std::min(region.x + region.width, image.width);
  const int y0 = std::max(region.y, 0), y1 = std::min(region.y + region.height, image.height);
  const int w = x1 - x0, h = y1 - y0;
  if (w <= 0 || h <= 0) return;
  Surface surface(cairo_image_surface_create(CAIRO_FORMAT_ARGB32, w, h), cairo_surface_destroy);
  if (cairo_surface_status(surface.get()) != CAIRO_STATUS_SUCCESS)
    throw std::runtime_error("cairo: cannot make an image surface");
  cairo_surface_flush(surface.get());
  unsigned char* data = cairo_image_surface_get_data(surface.get());
  const int stride = cairo_image_surface_get_stride(surface.get());
  // RGBA8 -> cairo's premultiplied native-endian ARGB, and back.
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* p = &image.rgba[(static_cast<std::size_t>(y0 + y) * image.width + x0) * 4];
    auto* q = reinterpret_cast<std::uint32_t*>(data + static_cast<std::size_t>(y) * stride);
    for (int x = 0; x < w; ++x, p += 4) {
      const unsigned a = p[3];
      const auto pm = [a](unsigned c) { return (c * a + 127) / 255; };
      q[x] = a << 24 | pm(p[0]) << 16 | pm(p[1]) << 8 | pm(p[2]);
    }
  }
  cairo_surface_mark_dirty(surface.get());
  {
    std::unique_ptr<cairo_t, decltype(&cairo_destroy)> cr(cairo_create(surface.get()),
                                                          cairo_destroy);
    cairo_translate(cr.get(), -x0, -y0);
    cairo_rectangle(cr.get(), region.x, region.y, region.width, region.height);
    cairo_clip(cr.get());
    draw(cr.get());
    if (cairo_status(cr.get()) != CAIRO_STATUS_SUCCESS)
      throw std::runtime_error(std::string("cairo: ") +
                               cairo_status_to_string(cairo_status(cr.get())));
  }
  cairo_surface_flush(surface.get());
  for (int y = 0; y < h; ++y) {
    std::uint8_t* p = &image.rgba[(static_cast<std::size_t>(y0 + y) * image.width + x0) * 4];
    const auto* q =
        reinterpret_cast<const std::uint32_t*>(data + static_cast<std::size_t>(y) * stride);
    for (int x = 0; x < w; ++x, p += 4) {
      const std::uint32_t v = q[x];
      const unsigned a = v >> 24;
      const auto un = [a](unsigned c) {
        return static_cast<std::uint8_t>(a == 0 ? 0 : std::min(255u, (c * 255 + a / 2) / a));
      };
      p[0] = un((v >> 16) & 0xFF), p[1] = un((v >> 8) & 0xFF), p[2] = un(v & 0xFF);
      p[3] = static_cast<std::uint8_t>(a);
    }
  }
}

void draw_figure(cairo_t* cr, const std::vector<PlotSpec>& specs,
                 const std::vector<Viewport>& panels, int width, int height, PlotFont& font) {
  if (specs.size() != panels.size())
    throw std::invalid_argument("draw_figure: one viewport per plot is needed");
  Rgba8 bg = specs.empty() ? Rgba8{255, 255, 255, 255} : specs.front().style.background;
  bg.a = 255;
  fill(cr, {0, 0, width, height}, bg);
  for (std::size_t i = 0; i < specs.size(); ++i)
    draw_plot(cr, specs[i], layout_plot(specs[i], panels[i], font), font);
}

Image render_plots(const std::vector<PlotSpec>& specs, const std::vector<Viewport>& panels,
                   int width, int height, const std::filesystem::path& font_path) {
  PlotFont font(font_path);
  Image image(width, height);
  draw_over_image(image, {0, 0, width, height},
                  [&](cairo_t* cr) { draw_figure(cr, specs, panels, width, height, font); });
  return image;
}

Image render_plot(const PlotSpec& spec, int width, int height, const std::filesystem::path& font) {
  return render_plots({spec}, {{0, 0, width, height}}, width, height, font);
}

}  // namespace gpf::render
