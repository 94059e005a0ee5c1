#pragma once
// 2D plot panels drawn by gpf itself: an axes box with linear or log10 axes, round tick values
// and their labels, axis labels and a title (Font markup: "u_x/σ", "β_w"), a legend, and series
// drawn as anti-aliased polylines (solid or dashed), markers with error bars, or step histograms,
// optionally over a colour image of gridded values with its colour bar (Heatmap).
//
// Two clients: standalone figures (gpf plot, gpf figures) and live panels burned into movie
// frames over the disks. Both go through the same three steps, so that a panel can share a
// framebuffer with other passes:
//   1. layout_plot(spec, panel viewport, font)   -> PlotLayout (pure CPU; measures text)
//   2. PlotPass::draw(spec, layout)              -> geometry into the current framebuffer (GL)
//   3. draw_plot_text(image, font, spec, layout) -> labels blended into the image after readback
// render_plot() does all three for one panel in its own image.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "render/frame/colorbar.hpp"  // decade_label, tick_label
#include "render/frame/colormap.hpp"
#include "render/frame/image.hpp"
#include "render/frame/text.hpp"
#include "render/gl/disk_pass.hpp"  // Viewport
#include "render/gl/gl_context.hpp"
#include "render/gl/shader.hpp"

namespace gpf::render {

enum class AxisScale { linear, log10 };

struct Axis {
  std::string label;  // Font markup, e.g. "u_x/σ"
  AxisScale scale = AxisScale::linear;
  // Unset ends follow the data: linear axes get a little room beyond the data, log axes are
  // widened to whole decades. A log axis ignores values <= 0.
  std::optional<double> lo, hi;
  int ticks = 5;  // about this many labelled ticks (linear axes)
};

enum class LineStyle { none, solid, dashed };
enum class Marker { none, circle, open_circle, square, open_square, diamond };

struct Series {
  std::string label;          // legend entry; empty: not in the legend
  std::vector<double> x, y;   // same size; a NaN (or <= 0 on a log axis) breaks the line
  std::vector<double> y_err;  // empty or the size of y: error bars of +- y_err
  // Step histogram: x holds bin edges (one more than y) and the line runs flat over each bin.
  bool steps = false;
  Rgba8 colour{0, 0, 0, 255};
  LineStyle line = LineStyle::solid;
  double line_px = 2;   // line width, pixels
  double dash_px = 12;  // dashed: length of a dash, and of a gap at 0.6 of it
  Marker marker = Marker::none;
  double marker_px = 9;  // marker diameter, pixels
};

// automatic: the corner of the box that hides no data, or else outside the box on the right.
enum class LegendPosition { none, top_right, top_left, bottom_right, bottom_left, automatic };

struct PlotStyle {
  Rgba8 background{255, 255, 255, 255};  // the whole panel; alpha < 255 lets a frame show through
  Rgba8 frame_fill{0, 0, 0, 0};          // inside the axes box, drawn over the background
  Rgba8 axes{0, 0, 0, 255};              // box, ticks
  Rgba8 text{0, 0, 0, 255};
  Rgba8 legend_fill{255, 255, 255, 220};
  int tick_px = 22;   // tick label font size
  int label_px = 26;  // axis label font size
  int title_px = 28;
  int legend_px = 20;
  double axes_px = 1.5;  // box and tick line width
  int tick_length = 8;   // major ticks point into the box; minor ones (log) are half as long
  int padding = 10;      // around the panel's contents, pixels
  // Publication style on white for a panel about height pixels tall.
  static PlotStyle paper(int height);
  // Light text on a dark translucent panel, for panels burned into movie frames.
  static PlotStyle overlay(int height);
};

// A colour image filling its part of the axes box, under the series: values on a regular grid of
// columns x rows over [x0, x1] x [y0, y1] in data units (row 0 at y0). Each pixel shows the mean
// of the cells whose centres it covers, or else the cell under its centre, so a grid finer than
// the pixels is box-filtered rather than aliased. Unset axis ends default to the grid's extent.
struct Heatmap {
  int columns = 0, rows = 0;
  std::vector<double> values;  // [rows][columns]; NaN cells leave the box's fill showing
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  const Colormap* map = &Colormap::viridis();
  double lo = 0, hi = 1;  // colour range, of log10(value) when log10 is set
  bool log10 = false;     // colours by log10 of the values (values <= 0 are missing)
  std::string colorbar;   // title of a colour bar under the x axis; empty: no bar
};

struct PlotSpec {
  std::string title;  // Font markup; empty: none
  Axis x, y;
  std::vector<Series> series;
  std::optional<Heatmap> image;
  LegendPosition legend = LegendPosition::automatic;
  PlotStyle style;
};

// Ticks of one axis: values inside the range, their labels ("0.25", "−2", "10⁻³") and, on log
// axes, unlabelled minor ticks at 2..9 times each decade.
struct Ticks {
  std::vector<double> major;
  std::vector<std::string> labels;  // one per major tick
  std::vector<double> minor;
  double step = 0;  // spacing of linear ticks; decades per tick on log axes
};

// Round ticks over [lo, hi] (1, 2 or 5 times a power of ten apart, about target of them).
Ticks linear_ticks(double lo, double hi, int target);
// Decades 10^k inside [lo, hi] (0 < lo < hi), every second or fifth one if there are many; a
// range of less than 2.5 decades gets 1, 2, 5 x 10^k as plain numbers (or linear ticks if even
// those are fewer than three).
Ticks log_ticks(double lo, double hi);

// The range an axis shows: its fixed ends, otherwise the data's (values of all series, with
// their error bars for y). Always lo < hi: an empty or one-value range is widened around the
// value (by 10 % of it, or by 1 when it is 0; one decade either side on a log axis).
struct AxisRange {
  double lo = 0, hi = 1;
};
AxisRange axis_range(const Axis& axis, const std::vector<Series>& series, bool is_y);

// Data value -> image pixel along one axis (x grows to the right, y downwards in the image).
struct AxisMap {
  AxisScale scale = AxisScale::linear;
  double lo = 0, hi = 1;  // data range
  double p0 = 0, p1 = 1;  // image coordinates of lo and hi (p1 < p0 for a y axis)
  // NaN for a value a log axis cannot show (<= 0).
  double to_pixel(double v) const;
  // The inverse of to_pixel.
  double from_pixel(double p) const;
};

// Where everything of a panel goes, in image pixels (top-left origin).
struct PlotLayout {
  Viewport panel;  // the whole panel (background)
  Viewport frame;  // the axes box; data are clipped to it
  AxisMap x, y;
  Ticks x_ticks, y_ticks;
  Viewport legend;                        // zero size when there is none
  int legend_row = 0, legend_sample = 0;  // legend row height and line-sample width
  int legend_px = 0;                      // legend font size (style's, or smaller to fit)
  std::vector<int> legend_entries;        // indices of the series listed, in order
  Viewport colorbar;                      // the heatmap's colour bar; zero size when none
  ColorbarStyle colorbar_style;
};

// Lays out a panel into the viewport: margins for tick labels, axis labels and title, measured
// with font; the ranges and ticks of both axes; the legend box.
PlotLayout layout_plot(const PlotSpec& spec, const Viewport& panel, Font& font);

// Draws the geometry of panels (background, box, ticks, series, legend samples) with GL into
// the context's framebuffer, blending over what is there.
class PlotPass {
 public:
  // Builds its programs and buffers in context (which must outlive the pass); throws GlError.
  explicit PlotPass(GlContext& context);
  ~PlotPass();
  PlotPass(const PlotPass&) = delete;
  PlotPass& operator=(const PlotPass&) = delete;

  void draw(const PlotSpec& spec, const PlotLayout& layout);

  struct Vertex;  // one corner of a primitive's quad (plot.cpp)

 private:
  void flush(std::vector<Vertex>& vertices);
  void draw_heatmap(const Heatmap& image, const PlotLayout& layout);
  GlContext& context_;
  std::unique_ptr<ShaderProgram> program_;
  int u_target_ = -1;
  unsigned vao_ = 0, vbo_ = 0;
  // The heatmap is coloured on the CPU and copied in through a texture (as the CPU disk path).
  unsigned texture_ = 0, fbo_ = 0;
  int texture_w_ = 0, texture_h_ = 0;
  std::vector<std::uint8_t> pixels_;
};

// Blends the panel's text (tick labels, axis labels, title, legend labels) and the heatmap's
// colour bar into image, which holds the framebuffer read back after PlotPass::draw. The y
// label is drawn rotated.
void draw_plot_text(Image& image, Font& font, const PlotSpec& spec, const PlotLayout& layout);

// An image of fixed size with its own GL context, font and pass, for drawing many figures in a
// row without a context each (gpf figures). Throws GlError, FontError.
class PlotCanvas {
 public:
  PlotCanvas(int width, int height, GlBackend backend = GlBackend::automatic,
             const std::filesystem::path& font = kDefaultFontPath);
  ~PlotCanvas();
  PlotCanvas(const PlotCanvas&) = delete;
  PlotCanvas& operator=(const PlotCanvas&) = delete;

  // Clears to the first spec's background (opaque), draws each spec in its viewport; the image
  // stays valid until the next call.
  const Image& render(const std::vector<PlotSpec>& specs, const std::vector<Viewport>& panels);
  Font& font() { return font_; }

 private:
  Font font_;
  std::unique_ptr<GlContext> context_;
  std::unique_ptr<PlotPass> pass_;
  Image image_;
};

// Several panels in one image of width x height: each spec in its viewport. Opens its own GL
// context (backend) and font. Throws GlError, FontError.
Image render_plots(const std::vector<PlotSpec>& specs, const std::vector<Viewport>& panels,
                   int width, int height, GlBackend backend = GlBackend::automatic,
                   const std::filesystem::path& font = kDefaultFontPath);
// One panel filling the image.
Image render_plot(const PlotSpec& spec, int width, int height,
                  GlBackend backend = GlBackend::automatic,
                  const std::filesystem::path& font = kDefaultFontPath);

// A grid of rows x cols equal panels covering width x height, row by row.
std::vector<Viewport> grid_panels(int width, int height, int rows, int cols);

// Distinct colours for series 0, 1, 2, ... (a colour-blind-safe qualitative palette).
Rgba8 series_colour(int index);
// Markers cycled with series_colour, so that prints in grey still tell series apart.
Marker series_marker(int index);

}  // namespace gpf::render
