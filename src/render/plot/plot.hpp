#pragma once
// 2D plot panels described as data, whatever draws them: an axes box with linear or log10 axes,
// round tick values and their labels, axis labels and a title (text markup: "u_x/σ", "β_w"), a
// legend, and series drawn as polylines (solid or dashed), markers with error bars or bands, or
// step histograms, optionally over a colour image of gridded values with its colour bar
// (Heatmap).
//
// A panel is drawn in two steps: layout_plot(spec, viewport, font) places everything in pixels
// (pure CPU, measuring text with the font that will draw it), then plot_draw.hpp draws spec and
// layout with cairo into a PNG, an SVG or a PDF (figure_file.hpp) or into a movie frame
// (overlay.hpp). The spec knows nothing of either.
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "render/frame/colorbar.hpp"  // decade_label, tick_label, ColorbarStyle
#include "render/frame/colormap.hpp"
#include "render/frame/image.hpp"

namespace gpf::render {

class PlotFont;

enum class AxisScale { linear, log10 };

struct Axis {
  // Text markup, e.g. "u_x/σ"; a unit goes last in brackets, "t  [√(d/g)]" (no bracket: the
  // quantity is a ratio, unit 1), which the data file (plot_csv) reads back.
  std::string label;
  AxisScale scale = AxisScale::linear;
  // Unset ends follow the data: linear axes get a little room beyond the data, log axes are
  // widened to whole decades. A log axis ignores values <= 0.
  std::optional<double> lo, hi;
  int ticks = 5;  // about this many labelled ticks (linear axes)
};

enum class LineStyle { none, solid, dashed };
enum class Marker { none, circle, open_circle, square, open_square, diamond };
// How y_err is shown: a bar with caps at each point, or a translucent band along the line (for
// series with many points, such as g(x)).
enum class ErrorStyle { bars, band };

struct Series {
  std::string label;          // legend entry; empty: not in the legend
  std::vector<double> x, y;   // same size; a NaN (or <= 0 on a log axis) breaks the line
  std::vector<double> y_err;  // empty or the size of y: errors of +- y_err
  ErrorStyle errors = ErrorStyle::bars;
  // Step histogram: x holds bin edges (one more than y) and the line runs flat over each bin.
  bool steps = false;
  Rgba8 colour{0, 0, 0, 255};
  LineStyle line = LineStyle::solid;
  double line_px = 2;   // line width, pixels
  double dash_px = 12;  // dashed: length of a dash, and of a gap at 0.6 of it
  Marker marker = Marker::none;
  double marker_px = 9;  // marker diameter, pixels
  // Its name in the data file (plot_csv) when it has no label, e.g. "uncorrelated (g = 1)"; a
  // series with neither (a casing under a line, drawn for contrast) is left out of the file.
  std::string name;
};

// automatic: a corner of the box that hides no data (not a point, marker, error bar, line or
// image cell), else outside the box (to its right or above it, the box made smaller; whichever
// leaves it larger, if that keeps 40 % of its area), else (a panel too small for that) the
// corner that hides the fewest.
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
  int min_legend_px = 6;  // the legend's type shrinks to fit its panel, down to this
  double axes_px = 1.5;   // box and tick line width
  int tick_length = 8;    // major ticks point into the box; minor ones (log) are half as long
  int padding = 10;       // around the panel's contents, pixels
  // Publication style on white for a panel about height pixels tall: type at 3 % of it (at
  // least 9 px).
  static PlotStyle paper(int height);
  // Light text on a dark translucent panel, for panels burned into a movie frame frame_height
  // pixels tall: type sized from the frame, not the panel (kOverlayTextFraction of its height,
  // at least kOverlayMinTextPx), so that it reads alike at 640x360 and at 1080p.
  static PlotStyle overlay(int frame_height);
};
inline constexpr double kOverlayTextFraction = 0.019;
inline constexpr int kOverlayMinTextPx = 11;

// Line widths and marker sizes of paper plots in proportion to the panel (1 px per 500), so
// that a 4K plot reads like a small one.
double paper_unit_px(int height);
// Series `index` of a paper plot: its colour and marker (series_colour, series_marker), a line
// 1.6 units wide, markers 7 units across, dashes 10 units long.
Series paper_series(int index, int height);
// A reference line of a paper plot (a Gaussian, an uncorrelated level): dashed, of that colour,
// 1.6 units wide with dashes of 10 units (thin: 1 unit, dashes of 8), no marker, no points yet.
Series paper_reference(const std::string& label, Rgba8 colour, int height, bool thin = false);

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
  std::string title;  // text markup; empty: none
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
  std::string title;                      // the spec's, or cut to the panel (ending in "…")
  int title_px = 0;                       // its size: the style's, or smaller to fit
  Viewport legend;                        // zero size when there is none
  bool legend_outside = false;            // beside or above the box rather than in it
  int legend_row = 0, legend_sample = 0;  // legend row height and line-sample width
  int legend_px = 0;                      // legend font size (style's, or smaller to fit)
  std::vector<int> legend_entries;        // indices of the series listed, in order
  Viewport colorbar;                      // the heatmap's colour bar; zero size when none
  ColorbarStyle colorbar_style;
};

// Lays out a panel into the viewport: margins for tick labels, axis labels and title, measured
// with font; the ranges and ticks of both axes; the legend box.
PlotLayout layout_plot(const PlotSpec& spec, const Viewport& panel, PlotFont& font);

// What the data of a panel cover, in image pixels: line segments (with their half width),
// markers and error bars, error bands, and the heatmap's box. The legend is placed off these.
struct Footprint {
  struct Segment {
    double x0, y0, x1, y1, half_width;
  };
  std::vector<Segment> segments;             // lines, error bars (markers: zero length)
  std::vector<std::array<double, 8>> quads;  // error bands, convex, corners x0 y0 .. x3 y3
  std::optional<Viewport> image;             // the heatmap's box
  // How many of these a rectangle overlaps (touching counts).
  std::size_t overlaps(double x, double y, double width, double height) const;
};
Footprint data_footprint(const PlotSpec& spec, const AxisMap& x, const AxisMap& y,
                         const Viewport& frame);

// A grid of rows x cols equal panels covering width x height, row by row.
std::vector<Viewport> grid_panels(int width, int height, int rows, int cols);

// Distinct colours for series 0, 1, 2, ... (a colour-blind-safe qualitative palette).
Rgba8 series_colour(int index);
// Markers cycled with series_colour, so that prints in grey still tell series apart.
Marker series_marker(int index);

}  // namespace gpf::render
