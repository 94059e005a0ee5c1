#include "render/plot/plot.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>

#include "render/frame/colorbar.hpp"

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

PlotStyle PlotStyle::overlay(int height) {
  PlotStyle s = paper(height);
  s.tick_px = scaled(height, 0.045, 8, 48);
  s.label_px = s.tick_px * 110 / 100;
  s.title_px = s.tick_px * 115 / 100;
  s.legend_px = s.tick_px * 90 / 100;
  s.background = {16, 16, 20, 170};
  s.axes = {215, 215, 220, 255};
  s.text = {235, 235, 235, 255};
  s.legend_fill = {16, 16, 20, 160};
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

// --- layout ------------------------------------------------------------------------------------

namespace {
Ticks axis_ticks(const Axis& axis, const AxisRange& r, int target) {
  return axis.scale == AxisScale::log10 ? log_ticks(r.lo, r.hi) : linear_ticks(r.lo, r.hi, target);
}

int max_width(Font& font, const std::vector<std::string>& labels, int px) {
  int w = 0;
  for (const std::string& s : labels) w = std::max(w, font.measure(s, px).width);
  return w;
}

// Gaps between a tick label and the box, and between the labels and the axis label.
int label_gap(const PlotStyle& s) {
  return std::max(2, s.tick_px * 2 / 5);
}
}  // namespace

PlotLayout layout_plot(const PlotSpec& spec, const Viewport& panel, Font& font) {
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
  L.y_ticks = axis_ticks(spec.y, yr, spec.y.ticks);
  const int gap = label_gap(s);
  const int tick_h = s.tick_px * 12 / 10;
  const int label_h = s.label_px * 13 / 10;
  const int left = s.padding + (spec.y.label.empty() ? 0 : label_h + gap) +
                   max_width(font, L.y_ticks.labels, s.tick_px) + gap;
  const int top = s.padding + (spec.title.empty() ? tick_h / 2 : s.title_px * 13 / 10 + gap);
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
  // Fewer x ticks when their labels would touch.
  for (int target = spec.x.ticks;; --target) {
    L.x_ticks = axis_ticks(spec.x, xr, target);
    int total = 0;
    for (const std::string& l : L.x_ticks.labels) total += font.measure(l, s.tick_px).width + gap;
    if (total < L.frame.width * 8 / 10 || target <= 2 || spec.x.scale == AxisScale::log10) break;
  }
  L.x = {spec.x.scale, xr.lo, xr.hi, double(L.frame.x), double(L.frame.x + L.frame.width)};
  L.y = {spec.y.scale, yr.lo, yr.hi, double(L.frame.y + L.frame.height), double(L.frame.y)};

  for (std::size_t i = 0; i < spec.series.size(); ++i)
    if (!spec.series[i].label.empty()) L.legend_entries.push_back(static_cast<int>(i));
  if (spec.legend != LegendPosition::none && !L.legend_entries.empty()) {
    const int inset = std::max(2, s.padding / 2) + s.tick_length;
    // Smaller type until the legend fits inside the box (long fit labels, small panels).
    for (L.legend_px = s.legend_px;; L.legend_px = std::max(6, L.legend_px * 9 / 10)) {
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
      if (fits || L.legend_px <= 6) break;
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
      // The corner that hides the fewest data: points, and lines sampled every few pixels.
      std::vector<std::array<double, 2>> pts;
      for (const Series& ser : spec.series) {
        const std::size_t n = std::min(ser.x.size(), ser.y.size());
        for (std::size_t i = 0; i < n; ++i) {
          const double x = L.x.to_pixel(ser.x[i]), y = L.y.to_pixel(ser.y[i]);
          if (!std::isfinite(x + y)) continue;
          pts.push_back({x, y});
          if (i + 1 < n && ser.line != LineStyle::none) {
            const double x1 = L.x.to_pixel(ser.x[i + 1]), y1 = L.y.to_pixel(ser.y[i + 1]);
            if (!std::isfinite(x1 + y1)) continue;
            const int steps = std::min(200, static_cast<int>(std::hypot(x1 - x, y1 - y) / 4));
            for (int k = 1; k < steps; ++k)
              pts.push_back({x + (x1 - x) * k / steps, y + (y1 - y) * k / steps});
          }
        }
      }
      std::size_t best = std::numeric_limits<std::size_t>::max();
      for (LegendPosition p : {LegendPosition::top_right, LegendPosition::top_left,
                               LegendPosition::bottom_right, LegendPosition::bottom_left}) {
        const Viewport v = place(p);
        std::size_t hidden = 0;
        for (const auto& q : pts)
          hidden += q[0] >= v.x && q[0] < v.x + v.width && q[1] >= v.y && q[1] < v.y + v.height;
        if (hidden < best) best = hidden, L.legend = v;
      }
      // Data in every corner: the legend goes to the right of a narrower box (unless that would
      // leave the box less than half the panel).
      const int outside = L.legend.width + 2 * inset;
      if (best > 0 && L.frame.width - outside > panel.width / 2) {
        L.frame.width -= outside;
        L.x.p1 = L.frame.x + L.frame.width;
        L.legend.x = L.frame.x + L.frame.width + 2 * inset;
        L.legend.y = L.frame.y;
      }
    }
  }
  if (bar) {
    const int w = std::max(1, L.frame.width * 3 / 5);
    L.colorbar = {L.frame.x + (L.frame.width - w) / 2,
                  L.frame.y + L.frame.height + axis_bottom + 2 * gap, w, bar_h};
  }
  return L;
}

// --- geometry ----------------------------------------------------------------------------------

struct PlotPass::Vertex {
  float px, py;
  float ax, ay, bx, by;
  float half_width, s0, dash, gap;
  float kind, ring;
  Rgba8 colour;
};

namespace {

enum Kind { kSegment = 0, kSquare = 1, kDiamond = 2, kRect = 3 };

// Collects primitives in framebuffer pixels (y upwards), converted from image pixels.
class Batch {
 public:
  using Vertex = PlotPass::Vertex;
  Batch(std::vector<Vertex>& out, int height) : out_(out), height_(height) {}

  void segment(double ax, double ay, double bx, double by, double width, Rgba8 c, double s0 = 0,
               double dash = 0, double gap = 0) {
    const double hw = 0.5 * width;
    ay = height_ - ay, by = height_ - by;
    double dx = bx - ax, dy = by - ay;
    const double len = std::hypot(dx, dy);
    if (len > 0) {
      dx /= len, dy /= len;
    } else {
      dx = 1, dy = 0;
    }
    const double e = hw + 1.5;  // room for the anti-aliased edge and the caps
    const double nx = -dy * e, ny = dx * e;
    const double p[4][2] = {{ax - dx * e + nx, ay - dy * e + ny},
                            {ax - dx * e - nx, ay - dy * e - ny},
                            {bx + dx * e + nx, by + dy * e + ny},
                            {bx + dx * e - nx, by + dy * e - ny}};
    quad(p, {ax, ay, bx, by}, hw, s0, dash, gap, kSegment, 0, c);
  }

  // A marker of diameter size centred at (x, y); ring > 0 draws an outline that wide.
  void marker(Marker m, double x, double y, double size, double ring, Rgba8 c) {
    if (m == Marker::none) return;
    const bool open = m == Marker::open_circle || m == Marker::open_square;
    const double r = 0.5 * size;
    const double rw = open ? 0.5 * ring : 0;
    if (m == Marker::circle || m == Marker::open_circle) {
      segment_point(x, y, r, rw, kSegment, c);
    } else if (m == Marker::square || m == Marker::open_square) {
      segment_point(x, y, r * 0.886, rw, kSquare, c);  // same area as the circle
    } else {
      segment_point(x, y, r * 0.886, rw, kDiamond, c);
    }
  }

  // Axis-aligned rectangle of image pixels.
  void rect(const Viewport& v, Rgba8 c) {
    if (c.a == 0 || v.width <= 0 || v.height <= 0) return;
    const double x0 = v.x, x1 = v.x + v.width;
    const double y0 = height_ - (v.y + v.height), y1 = height_ - v.y;
    const double p[4][2] = {{x0 - 1, y0 - 1}, {x1 + 1, y0 - 1}, {x0 - 1, y1 + 1}, {x1 + 1, y1 + 1}};
    quad(p, {x0, y0, x1, y1}, 0, 0, 0, 0, kRect, 0, c);
  }

 private:
  void segment_point(double x, double y, double hw, double ring, Kind kind, Rgba8 c) {
    y = height_ - y;
    const double e = hw + 1.5;
    const double p[4][2] = {{x - e, y - e}, {x + e, y - e}, {x - e, y + e}, {x + e, y + e}};
    quad(p, {x, y, x, y}, hw, 0, 0, 0, kind, ring, c);
  }

  void quad(const double (&p)[4][2], std::array<double, 4> ends, double hw, double s0, double dash,
            double gap, Kind kind, double ring, Rgba8 c) {
    static constexpr int kOrder[6] = {0, 1, 2, 2, 1, 3};
    for (int k : kOrder)
      out_.push_back({float(p[k][0]), float(p[k][1]), float(ends[0]), float(ends[1]),
                      float(ends[2]), float(ends[3]), float(hw), float(s0), float(dash), float(gap),
                      float(kind), float(ring), c});
  }

  std::vector<Vertex>& out_;
  int height_;
};

// A polyline through image points, broken at NaN, dashed along its arc length if asked.
void polyline(Batch& b, const std::vector<std::array<double, 2>>& pts, const Series& s) {
  const bool dashed = s.line == LineStyle::dashed;
  const double dash = dashed ? std::max(1.0, s.dash_px) : 0, gap = dashed ? 0.6 * dash : 0;
  double arc = 0;
  for (std::size_t i = 1; i < pts.size(); ++i) {
    const auto& p = pts[i - 1];
    const auto& q = pts[i];
    if (!std::isfinite(p[0] + p[1] + q[0] + q[1])) {
      arc = 0;
      continue;
    }
    b.segment(p[0], p[1], q[0], q[1], s.line_px, s.colour, arc, dash, gap);
    arc += std::hypot(q[0] - p[0], q[1] - p[1]);
  }
}

// Puts a thin horizontal or vertical line on whole pixels: one of odd width (rounded) centred
// on a pixel centre, one of even width on a pixel edge. Unsnapped, a 1 px box line at an
// integer coordinate would be two half-grey pixel rows.
double snap(double c, double width) {
  const long w = std::lround(width);
  return w % 2 == 1 ? std::floor(c) + 0.5 : std::round(c);
}

void set_scissor(const GlFunctions& gl, int height, const Viewport& v) {
  gl.Scissor(v.x, height - (v.y + v.height), std::max(0, v.width), std::max(0, v.height));
}

}  // namespace

PlotPass::PlotPass(GlContext& context) : context_(context) {
  context_.make_current();
  program_ =
      std::make_unique<ShaderProgram>(context_, load_shader("line.vert"), load_shader("line.frag"));
  u_target_ = program_->uniform("u_target");
  const GlFunctions& gl = context_.gl();
  gl.GenVertexArrays(1, &vao_);
  gl.BindVertexArray(vao_);
  gl.GenBuffers(1, &vbo_);
  gl.BindBuffer(GL_ARRAY_BUFFER, vbo_);
  const auto stride = static_cast<GLsizei>(sizeof(Vertex));
  const auto at = [](std::size_t offset) { return reinterpret_cast<const void*>(offset); };
  gl.EnableVertexAttribArray(0);
  gl.VertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, stride, at(offsetof(Vertex, px)));
  gl.EnableVertexAttribArray(1);
  gl.VertexAttribPointer(1, 4, GL_FLOAT, GL_FALSE, stride, at(offsetof(Vertex, ax)));
  gl.EnableVertexAttribArray(2);
  gl.VertexAttribPointer(2, 4, GL_FLOAT, GL_FALSE, stride, at(offsetof(Vertex, half_width)));
  gl.EnableVertexAttribArray(3);
  gl.VertexAttribPointer(3, 2, GL_FLOAT, GL_FALSE, stride, at(offsetof(Vertex, kind)));
  gl.EnableVertexAttribArray(4);
  gl.VertexAttribPointer(4, 4, GL_UNSIGNED_BYTE, GL_TRUE, stride, at(offsetof(Vertex, colour)));
  gl.BindVertexArray(0);
  context_.check("setting up the plot pass");
}

PlotPass::~PlotPass() {
  try {
    context_.make_current();
    context_.gl().DeleteBuffers(1, &vbo_);
    context_.gl().DeleteVertexArrays(1, &vao_);
    if (fbo_) context_.gl().DeleteFramebuffers(1, &fbo_);
    if (texture_) context_.gl().DeleteTextures(1, &texture_);
  } catch (const GlError&) {
    // The context is going away anyway; its objects go with it.
  }
}

void PlotPass::flush(std::vector<Vertex>& v) {
  if (v.empty()) return;
  const GlFunctions& gl = context_.gl();
  gl.BindBuffer(GL_ARRAY_BUFFER, vbo_);
  gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(v.size() * sizeof(Vertex)), v.data(),
                GL_STREAM_DRAW);
  gl.DrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(v.size()));
  v.clear();
}

void PlotPass::draw_heatmap(const Heatmap& h, const PlotLayout& L) {
  if (h.columns < 1 || h.rows < 1 ||
      h.values.size() != static_cast<std::size_t>(h.columns) * static_cast<std::size_t>(h.rows))
    return;
  const GlFunctions& gl = context_.gl();
  const int W = context_.width(), H = context_.height();
  // The box in framebuffer coordinates (y upwards), clipped to the framebuffer.
  const int x0 = std::max(0, L.frame.x), x1 = std::min(W, L.frame.x + L.frame.width);
  const int y0 = std::max(0, H - (L.frame.y + L.frame.height)), y1 = std::min(H, H - L.frame.y);
  const int w = x1 - x0, hh = y1 - y0;
  if (w <= 0 || hh <= 0) return;
  // The cells [first, last) each pixel averages along one axis, from the pixel's edges in data
  // units: those whose centres it covers, or the one under its centre; none outside the grid.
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
      h.columns, h.x0, h.x1, [&](int i) { return L.x.from_pixel(x0 + i); }, w);
  // Framebuffer row y0 + j is image row H - 1 - (y0 + j): its lower edge is image y H - (y0 + j).
  const std::vector<Span> rows = spans(
      h.rows, h.y0, h.y1, [&](int j) { return L.y.from_pixel(H - (y0 + j)); }, hh);
  GLint target = 0;
  gl.GetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &target);
  pixels_.resize(static_cast<std::size_t>(w) * hh * 4);
  gl.BindFramebuffer(GL_READ_FRAMEBUFFER, static_cast<GLuint>(target));
  gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
  gl.ReadPixels(x0, y0, w, hh, GL_RGBA, GL_UNSIGNED_BYTE, pixels_.data());
  const auto colour_value = [&](double v) {
    if (!h.log10) return v;
    return v > 0 ? std::log10(v) : kNaN;
  };
  for (int j = 0; j < hh; ++j) {
    const Span r = rows[static_cast<std::size_t>(j)];
    if (r.last <= r.first) continue;
    for (int i = 0; i < w; ++i) {
      const Span c = cols[static_cast<std::size_t>(i)];
      if (c.last <= c.first) continue;
      double sum = 0;
      int n = 0;
      for (int rr = r.first; rr < r.last; ++rr)
        for (int cc = c.first; cc < c.last; ++cc) {
          const double v = colour_value(h.values[static_cast<std::size_t>(rr) * h.columns + cc]);
          if (std::isfinite(v)) sum += v, ++n;
        }
      if (n == 0) continue;
      const Rgba8 col = h.map->map8(sum / n, h.lo, h.hi);
      std::uint8_t* p = &pixels_[(static_cast<std::size_t>(j) * w + i) * 4];
      p[0] = col.r, p[1] = col.g, p[2] = col.b, p[3] = 255;
    }
  }
  if (!fbo_) gl.GenFramebuffers(1, &fbo_);
  if (!texture_) gl.GenTextures(1, &texture_);
  gl.BindTexture(GL_TEXTURE_2D, texture_);
  gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
  if (w != texture_w_ || hh != texture_h_) {
    gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, w, hh, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
    texture_w_ = w, texture_h_ = hh;
    gl.BindFramebuffer(GL_READ_FRAMEBUFFER, fbo_);
    gl.FramebufferTexture2D(GL_READ_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, texture_, 0);
  }
  gl.TexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, w, hh, GL_RGBA, GL_UNSIGNED_BYTE, pixels_.data());
  gl.BindTexture(GL_TEXTURE_2D, 0);
  gl.BindFramebuffer(GL_READ_FRAMEBUFFER, fbo_);
  gl.Disable(GL_SCISSOR_TEST);
  gl.BlitFramebuffer(0, 0, w, hh, x0, y0, x1, y1, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  gl.Enable(GL_SCISSOR_TEST);
  gl.BindFramebuffer(GL_READ_FRAMEBUFFER, static_cast<GLuint>(target));
  context_.check("drawing a heatmap");
}

void PlotPass::draw(const PlotSpec& spec, const PlotLayout& L) {
  const PlotStyle& st = spec.style;
  context_.make_current();
  const GlFunctions& gl = context_.gl();
  const int H = context_.height();
  gl.UseProgram(program_->id());
  gl.Uniform2f(u_target_, static_cast<float>(context_.width()), static_cast<float>(H));
  gl.BindVertexArray(vao_);
  gl.Enable(GL_SCISSOR_TEST);
  gl.Enable(GL_BLEND);
  gl.BlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
  std::vector<Vertex> v;
  Batch b(v, H);

  set_scissor(gl, H, L.panel);
  b.rect(L.panel, st.background);
  b.rect(L.frame, st.frame_fill);
  flush(v);
  if (spec.image) draw_heatmap(*spec.image, L);

  // Data, clipped to the box.
  set_scissor(gl, H, L.frame);
  std::vector<std::array<double, 2>> pts;
  for (const Series& s : spec.series) {
    const std::size_t n = s.y.size();
    if (s.line != LineStyle::none) {
      pts.clear();
      if (s.steps) {
        for (std::size_t i = 0; i < n && i + 1 < s.x.size(); ++i) {
          const double py = L.y.to_pixel(s.y[i]);
          // A bin the axis cannot show (zero on a log axis) breaks the outline.
          if (!std::isfinite(py)) {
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
      polyline(b, pts, s);
    }
    // Markers and error bars sit at the points (bin centres for histograms).
    const double cap = 0.5 * std::max(s.marker_px, 4.0 * s.line_px);
    const double bar_w = std::max(1.0, 0.6 * s.line_px);
    for (std::size_t i = 0; i < n && i < s.x.size(); ++i) {
      const double xv =
          s.steps ? (i + 1 < s.x.size() ? 0.5 * (s.x[i] + s.x[i + 1]) : kNaN) : s.x[i];
      const double px = L.x.to_pixel(xv), py = L.y.to_pixel(s.y[i]);
      if (!std::isfinite(px) || !std::isfinite(py)) continue;
      if (i < s.y_err.size() && std::isfinite(s.y_err[i]) && s.y_err[i] > 0) {
        const double bx = snap(px, bar_w);
        double lo = L.y.to_pixel(s.y[i] - s.y_err[i]);
        const double hi = L.y.to_pixel(s.y[i] + s.y_err[i]);
        if (!std::isfinite(lo)) lo = L.frame.y + L.frame.height + cap;  // below a log axis
        b.segment(bx, lo, bx, hi, bar_w, s.colour);
        b.segment(bx - cap, snap(lo, bar_w), bx + cap, snap(lo, bar_w), bar_w, s.colour);
        b.segment(bx - cap, snap(hi, bar_w), bx + cap, snap(hi, bar_w), bar_w, s.colour);
      }
      b.marker(s.marker, px, py, s.marker_px, std::max(1.0, s.line_px), s.colour);
    }
  }
  flush(v);

  // Box and ticks on all four sides, inwards.
  set_scissor(gl, H, L.panel);
  const double aw = st.axes_px, tl = st.tick_length;
  // The box's lines lie on its outermost pixels (snapped), inside the frame's viewport.
  const auto outline = [&](double x0, double y0, double x1, double y1, double w) {
    b.segment(x0, y0, x1, y0, w, st.axes);
    b.segment(x0, y1, x1, y1, w, st.axes);
    b.segment(x0, y0, x0, y1, w, st.axes);
    b.segment(x1, y0, x1, y1, w, st.axes);
  };
  const double fx0 = snap(L.frame.x, aw), fx1 = snap(L.frame.x + L.frame.width - 1, aw);
  const double fy0 = snap(L.frame.y, aw), fy1 = snap(L.frame.y + L.frame.height - 1, aw);
  outline(fx0, fy0, fx1, fy1, aw);
  const auto ticks_x = [&](const std::vector<double>& values, double len) {
    for (double t : values) {
      const double px = snap(L.x.to_pixel(t), aw);
      if (!(px >= fx0 - 1 && px <= fx1 + 1)) continue;
      b.segment(px, fy1, px, fy1 - len, aw, st.axes);
      b.segment(px, fy0, px, fy0 + len, aw, st.axes);
    }
  };
  const auto ticks_y = [&](const std::vector<double>& values, double len) {
    for (double t : values) {
      const double py = snap(L.y.to_pixel(t), aw);
      if (!(py >= fy0 - 1 && py <= fy1 + 1)) continue;
      b.segment(fx0, py, fx0 + len, py, aw, st.axes);
      b.segment(fx1, py, fx1 - len, py, aw, st.axes);
    }
  };
  ticks_x(L.x_ticks.major, tl);
  ticks_x(L.x_ticks.minor, 0.5 * tl);
  ticks_y(L.y_ticks.major, tl);
  ticks_y(L.y_ticks.minor, 0.5 * tl);

  // Legend: box, then a sample of each entry's line and marker.
  if (L.legend.width > 0) {
    b.rect(L.legend, st.legend_fill);
    const double bw = std::max(1.0, 0.7 * aw);
    const double lx0 = snap(L.legend.x, bw), lx1 = snap(L.legend.x + L.legend.width - 1, bw);
    const double ly0 = snap(L.legend.y, bw), ly1 = snap(L.legend.y + L.legend.height - 1, bw);
    outline(lx0, ly0, lx1, ly1, bw);
    const int pad = std::max(2, L.legend_px / 2);
    for (std::size_t k = 0; k < L.legend_entries.size(); ++k) {
      const Series& s = spec.series[L.legend_entries[k]];
      const double cy = L.legend.y + pad / 2.0 + (k + 0.5) * L.legend_row;
      const double x0 = L.legend.x + pad, x1 = x0 + L.legend_sample;
      if (s.line != LineStyle::none) {
        const double dash = std::min(s.dash_px, L.legend_sample / 2.6);
        b.segment(x0, cy, x1, cy, s.line_px, s.colour, 0, s.line == LineStyle::dashed ? dash : 0,
                  0.6 * dash);
      }
      b.marker(s.marker, 0.5 * (x0 + x1), cy, s.marker_px, std::max(1.0, s.line_px), s.colour);
    }
  }
  flush(v);
  gl.BindVertexArray(0);
  gl.Disable(GL_SCISSOR_TEST);
  context_.check("drawing a plot");
}

// --- text --------------------------------------------------------------------------------------

namespace {
// Draws utf8 turned a quarter left (reading upwards) with the centre of its baseline box at
// (cx, cy): drawn upright into a scratch image, whose alpha is then the coverage.
void draw_rotated(Image& image, Font& font, std::string_view utf8, int px, int cx, int cy,
                  Rgba8 c) {
  const TextExtent e = font.measure(utf8, px);
  const int w = e.width + 2, h = e.ascent + e.descent + 2;
  Image scratch(w, h);
  font.draw(scratch, 1, 1 + e.ascent, utf8, px, {255, 255, 255, 255});
  const int x0 = cx - h / 2, y0 = cy - w / 2;
  for (int sy = 0; sy < h; ++sy)
    for (int sx = 0; sx < w; ++sx) {
      const unsigned a = scratch.rgba[(static_cast<std::size_t>(sy) * w + sx) * 4 + 3] * c.a / 255;
      if (a == 0) continue;
      // Upright (sx, sy) goes to (sy, w - 1 - sx): the text's left end at the bottom.
      const int tx = x0 + sy, ty = y0 + (w - 1 - sx);
      if (tx < 0 || ty < 0 || tx >= image.width || ty >= image.height) continue;
      std::uint8_t* p = &image.rgba[(static_cast<std::size_t>(ty) * image.width + tx) * 4];
      p[0] = static_cast<std::uint8_t>((c.r * a + p[0] * (255 - a) + 127) / 255);
      p[1] = static_cast<std::uint8_t>((c.g * a + p[1] * (255 - a) + 127) / 255);
      p[2] = static_cast<std::uint8_t>((c.b * a + p[2] * (255 - a) + 127) / 255);
      p[3] = static_cast<std::uint8_t>(std::min(255u, a + p[3] * (255 - a) / 255));
    }
}
}  // namespace

void draw_plot_text(Image& image, Font& font, const PlotSpec& spec, const PlotLayout& L) {
  const PlotStyle& s = spec.style;
  const int gap = label_gap(s);
  const TextExtent digit = font.measure("0", s.tick_px);
  // The visual middle of digits is about 0.36 em above the baseline (DejaVu: cap height 0.73).
  const int digit_mid = s.tick_px * 36 / 100;
  const int fy1 = L.frame.y + L.frame.height;
  for (std::size_t i = 0; i < L.x_ticks.major.size(); ++i) {
    const double px = L.x.to_pixel(L.x_ticks.major[i]);
    const TextExtent e = font.measure(L.x_ticks.labels[i], s.tick_px);
    font.draw(image, static_cast<int>(std::lround(px)) - e.width / 2, fy1 + gap + digit.ascent,
              L.x_ticks.labels[i], s.tick_px, s.text);
  }
  int widest = 0;
  for (std::size_t i = 0; i < L.y_ticks.major.size(); ++i) {
    const double py = L.y.to_pixel(L.y_ticks.major[i]);
    const TextExtent e = font.measure(L.y_ticks.labels[i], s.tick_px);
    widest = std::max(widest, e.width);
    font.draw(image, L.frame.x - gap - e.width, static_cast<int>(std::lround(py)) + digit_mid,
              L.y_ticks.labels[i], s.tick_px, s.text);
  }
  if (!spec.x.label.empty()) {
    const TextExtent e = font.measure(spec.x.label, s.label_px);
    const int baseline = fy1 + gap + s.tick_px * 12 / 10 + gap + e.ascent;
    font.draw(image, L.frame.x + (L.frame.width - e.width) / 2, baseline, spec.x.label, s.label_px,
              s.text);
  }
  if (!spec.y.label.empty()) {
    const int label_h = s.label_px * 13 / 10;
    const int cx = L.frame.x - gap - widest - gap - label_h / 2;
    draw_rotated(image, font, spec.y.label, s.label_px, cx, L.frame.y + L.frame.height / 2, s.text);
  }
  if (!spec.title.empty()) {
    // Centred over the box, but kept inside the panel; smaller type if it is wider than that.
    int px = s.title_px;
    TextExtent e = font.measure(spec.title, px);
    const int room = L.panel.width - 2 * s.padding;
    std::string title = spec.title;
    while (e.width > room && px > 6) e = font.measure(title, px = std::max(6, px * 9 / 10));
    // Still too wide: cut it (by whole UTF-8 characters) and end it with an ellipsis.
    const std::string ellipsis = "\u2026";
    while (e.width > room && !title.empty()) {
      if (title.ends_with(ellipsis)) title.resize(title.size() - ellipsis.size());
      while (!title.empty() && (static_cast<unsigned char>(title.back()) & 0xC0) == 0x80)
        title.pop_back();  // continuation bytes of the last character
      if (!title.empty()) title.pop_back();
      title += ellipsis;
      e = font.measure(title, px);
    }
    const int x = std::clamp(
        L.frame.x + (L.frame.width - e.width) / 2, L.panel.x + s.padding,
        std::max(L.panel.x + s.padding, L.panel.x + L.panel.width - s.padding - e.width));
    font.draw(image, x, L.panel.y + s.padding + font.measure(title, s.title_px).ascent, title, px,
              s.text);
  }
  if (spec.image && L.colorbar.width > 0)
    draw_colorbar(image, font, *spec.image->map, spec.image->lo, spec.image->hi, L.colorbar,
                  spec.image->colorbar, L.colorbar_style);
  if (L.legend.width > 0) {
    const int pad = std::max(2, L.legend_px / 2);
    const int mid = L.legend_px * 36 / 100;
    for (std::size_t k = 0; k < L.legend_entries.size(); ++k) {
      const int cy = L.legend.y + pad / 2 + static_cast<int>((k + 0.5) * L.legend_row);
      font.draw(image, L.legend.x + pad + L.legend_sample + pad, cy + mid,
                spec.series[L.legend_entries[k]].label, L.legend_px, s.text);
    }
  }
}

// --- whole images ------------------------------------------------------------------------------

PlotCanvas::PlotCanvas(int width, int height, GlBackend backend, const std::filesystem::path& font)
    : font_(font),
      context_(GlContext::create(backend, width, height)),
      pass_(std::make_unique<PlotPass>(*context_)) {}

PlotCanvas::~PlotCanvas() {
  pass_.reset();  // its GL objects go before the context
}

const Image& PlotCanvas::render(const std::vector<PlotSpec>& specs,
                                const std::vector<Viewport>& panels) {
  if (specs.size() != panels.size())
    throw std::invalid_argument("PlotCanvas::render: one viewport per plot is needed");
  std::vector<PlotLayout> layouts;
  for (std::size_t i = 0; i < specs.size(); ++i)
    layouts.push_back(layout_plot(specs[i], panels[i], font_));
  Rgba8 bg = specs.empty() ? Rgba8{255, 255, 255, 255} : specs.front().style.background;
  bg.a = 255;
  context_->clear(bg);
  for (std::size_t i = 0; i < specs.size(); ++i) pass_->draw(specs[i], layouts[i]);
  context_->read_pixels(image_);
  for (std::size_t i = 0; i < specs.size(); ++i)
    draw_plot_text(image_, font_, specs[i], layouts[i]);
  return image_;
}

Image render_plots(const std::vector<PlotSpec>& specs, const std::vector<Viewport>& panels,
                   int width, int height, GlBackend backend, const std::filesystem::path& font) {
  if (specs.size() != panels.size())
    throw std::invalid_argument("render_plots: one viewport per plot is needed");
  PlotCanvas canvas(width, height, backend, font);
  return canvas.render(specs, panels);
}

Image render_plot(const PlotSpec& spec, int width, int height, GlBackend backend,
                  const std::filesystem::path& font) {
  return render_plots({spec}, {{0, 0, width, height}}, width, height, backend, font);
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
