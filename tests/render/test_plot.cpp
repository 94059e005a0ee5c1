// Plot panels: tick values, axis ranges and mappings (pure), drawn panels whose curves and
// heatmap cells must land on the pixels the layout's mapping predicts, legends off the data,
// type that grows with the image, and figure files: SVG (well-formed XML with one path per
// series and one text group per label), PDF, CSV, and the extensions allowed.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "common/vocabulary.hpp"
#include "render/output/png_writer.hpp"
#include "render/plot/figure_file.hpp"
#include "render/plot/plot.hpp"
#include "render/plot/plot_draw.hpp"

#include "plot_test_support.hpp"

using namespace gpf::render;
using gpf::CameraKind;
using gpf::ColorBy;
using gpf::ColormapChoice;
using gpf::name_of;
using gpf::Panel;
using gpf::PanelKind;
using gpf::WallSide;

namespace {

bool is_round_step(double step) {
  const double m = step / std::pow(10.0, std::floor(std::log10(step) + 1e-12));
  return std::fabs(m - 1) < 1e-9 || std::fabs(m - 2) < 1e-9 || std::fabs(m - 5) < 1e-9 ||
         std::fabs(m - 10) < 1e-9;
}

bool near(Rgba8 a, Rgba8 b, int tol) {
  return std::abs(a.r - b.r) <= tol && std::abs(a.g - b.g) <= tol && std::abs(a.b - b.b) <= tol;
}

constexpr Rgba8 kRed{220, 0, 0, 255};
constexpr Rgba8 kWhite{255, 255, 255, 255};

}  // namespace

TEST(PlotTicks, LinearTicksAreRoundAndInsideTheRange) {
  const Ticks t = linear_ticks(0, 1, 5);
  ASSERT_EQ(t.major.size(), 6u);
  EXPECT_DOUBLE_EQ(t.step, 0.2);
  EXPECT_EQ(t.labels.front(), "0.0");
  EXPECT_EQ(t.labels.back(), "1.0");
  for (auto [lo, hi] : {std::pair{-3.7, 12.2}, {0.0013, 0.0071}, {-250.0, -20.0}, {1e5, 3e5}}) {
    const Ticks u = linear_ticks(lo, hi, 5);
    ASSERT_GE(u.major.size(), 2u) << lo << " " << hi;
    EXPECT_TRUE(is_round_step(u.step)) << u.step;
    for (std::size_t i = 0; i < u.major.size(); ++i) {
      EXPECT_GE(u.major[i], lo - 1e-12);
      EXPECT_LE(u.major[i], hi + 1e-12);
      // Multiples of the step (to round-off relative to the step).
      EXPECT_NEAR(u.major[i] / u.step, std::round(u.major[i] / u.step), 1e-6);
    }
    EXPECT_EQ(u.labels.size(), u.major.size());
  }
  EXPECT_EQ(linear_ticks(-250, -20, 5).labels.front(), "\u2212250");
}

TEST(PlotTicks, ZeroWidthRangeStillGetsTicksAroundTheValue) {
  const Ticks t = linear_ticks(3, 3, 5);
  ASSERT_GE(t.major.size(), 2u);
  EXPECT_LE(t.major.front(), 3.0);
  EXPECT_GE(t.major.back(), 3.0);
  const Ticks z = linear_ticks(0, 0, 5);
  ASSERT_GE(z.major.size(), 2u);
  EXPECT_LT(z.major.front(), 0.0);
  EXPECT_GT(z.major.back(), 0.0);
}

TEST(PlotTicks, LogTicksAreDecadesWithMinorTicks) {
  const Ticks t = log_ticks(1e-4, 1);
  ASSERT_EQ(t.major.size(), 5u);
  EXPECT_NEAR(t.major.front(), 1e-4, 1e-18);
  EXPECT_NEAR(t.major.back(), 1.0, 1e-12);
  EXPECT_EQ(t.labels.front(), "10\u207b\u2074");
  EXPECT_EQ(t.labels.back(), "10\u2070");
  EXPECT_EQ(t.minor.size(), 4u * 8u);  // 2..9 in each of the four decades
  // Many decades: every fifth one labelled, so that labels do not crowd.
  const Ticks many = log_ticks(1e-12, 1e6);
  ASSERT_EQ(many.major.size(), 4u);  // 1e-10, 1e-5, 1, 1e5
  EXPECT_DOUBLE_EQ(many.step, 5);
  EXPECT_EQ(many.labels[1], "10\u207b\u2075");
  // Within one decade: 1-2-5 ticks, or linear ones if those are too few.
  const Ticks narrow = log_ticks(0.3, 4);
  ASSERT_EQ(narrow.major.size(), 3u);
  EXPECT_EQ(narrow.labels[0], "0.5");
  EXPECT_EQ(narrow.labels[2], "2");
  // Under 2.5 decades: 1-2-5 labels as plain numbers, the rest minor.
  const Ticks two = log_ticks(0.1, 8);
  ASSERT_EQ(two.labels, (std::vector<std::string>{"0.1", "0.2", "0.5", "1", "2", "5"}));
  EXPECT_EQ(two.minor.size(), 6u + 6u - 1u);  // 0.3 0.4 0.6-0.9, 3 4 6 7 (8 is the end: in)
  const Ticks tiny = log_ticks(2, 9);
  ASSERT_GE(tiny.major.size(), 2u);
  for (double v : tiny.major) {
    EXPECT_GE(v, 2.0);
    EXPECT_LE(v, 9.0);
  }
  EXPECT_TRUE(log_ticks(-1, 10).major.empty());  // no log axis through zero
  EXPECT_EQ(decade_label(12), "10\u00b9\u00b2");
}

TEST(PlotAxes, RangesFollowTheDataWithFixedEndsKept) {
  Series s;
  s.x = {0, 1, 2, 3};
  s.y = {0.003, 0.9, 0.0, -1.0};  // zero and a negative value cannot be shown on a log axis
  Axis log_axis;
  log_axis.scale = AxisScale::log10;
  const AxisRange r = axis_range(log_axis, {s}, true);
  EXPECT_NEAR(r.lo, 1e-3, 1e-15);
  EXPECT_NEAR(r.hi, 1.0, 1e-12);
  Axis lin;
  const AxisRange x = axis_range(lin, {s}, false);
  EXPECT_NEAR(x.lo, -0.12, 1e-12);  // 4 % of the span beyond the data
  EXPECT_NEAR(x.hi, 3.12, 1e-12);
  lin.lo = 0;
  EXPECT_DOUBLE_EQ(axis_range(lin, {s}, false).lo, 0);
  // Values 0.68 .. 0.72 over a fixed lo = 0: room above in proportion to the span shown.
  Series nu;
  nu.x = {0, 1};
  nu.y = {0.68, 0.72};
  Axis from_zero;
  from_zero.lo = 0;
  EXPECT_NEAR(axis_range(from_zero, {nu}, true).hi, 0.72 * 1.04, 1e-12);
  // One value: widened around it, and error bars count.
  Series one;
  one.x = {5};
  one.y = {5};
  const AxisRange w = axis_range(Axis{}, {one}, true);
  EXPECT_LT(w.lo, 5);
  EXPECT_GT(w.hi, 5);
  one.y_err = {2};
  const AxisRange e = axis_range(Axis{}, {one}, true);
  EXPECT_LE(e.lo, 3);
  EXPECT_GE(e.hi, 7);
}

TEST(PlotAxes, LogMappingPutsTheMiddleDecadeHalfway) {
  const AxisMap m{AxisScale::log10, 1, 100, 300, 100};  // a y axis: 1 at row 300, 100 at row 100
  EXPECT_NEAR(m.to_pixel(10), 200, 1e-9);
  EXPECT_NEAR(m.to_pixel(1), 300, 1e-9);
  EXPECT_NEAR(m.to_pixel(1000), 0, 1e-9);
  EXPECT_TRUE(std::isnan(m.to_pixel(0)));
  EXPECT_TRUE(std::isnan(m.to_pixel(-3)));
  const AxisMap lin{AxisScale::linear, -1, 1, 50, 150};
  EXPECT_NEAR(lin.to_pixel(0), 100, 1e-12);
}

namespace {

// A 480 x 360 panel with fixed axes [0, 10] x [0, 10].
PlotSpec fixed_spec(const std::string& title) {
  PlotSpec spec;
  spec.style = PlotStyle::paper(360);
  spec.x = {"x", AxisScale::linear, 0.0, 10.0, 5};
  spec.y = {"P(u_x)", AxisScale::linear, 0.0, 10.0, 5};
  spec.title = title;
  return spec;
}

using gpf_test::Drawn;

Drawn draw(const PlotSpec& spec, int w = 480, int h = 360) {
  return gpf_test::draw(spec, w, h);
}

Rgba8 pixel(const Image& im, double x, double y) {
  return im.at(static_cast<int>(std::floor(x)), static_cast<int>(std::floor(y)));
}

}  // namespace

TEST(PlotDraw, CurvesLandOnTheMappedPixels) {
  PlotSpec spec = fixed_spec("curves");
  Series flat;  // y = 5, 4 px wide
  flat.x = {0, 10};
  flat.y = {5, 5};
  flat.colour = kRed;
  flat.line_px = 4;
  Series diag;  // y = x, blue
  diag.x = {0, 10};
  diag.y = {0, 10};
  diag.colour = {0, 0, 220, 255};
  diag.line_px = 3;
  spec.series = {flat, diag};
  spec.legend = LegendPosition::none;
  const Drawn d = draw(spec);
  const PlotLayout& L = d.layout;
  const double row = L.y.to_pixel(5);
  for (double xv : {1.0, 3.0, 7.0, 9.0}) {
    const double col = L.x.to_pixel(xv);
    EXPECT_TRUE(near(pixel(d.image, col, row), kRed, 10)) << xv;
    // 2 px half width + 1 px of anti-aliasing: 5 px away is background.
    EXPECT_TRUE(near(pixel(d.image, col, row - 5), kWhite, 2)) << xv;
    EXPECT_TRUE(near(pixel(d.image, col, row + 5), kWhite, 2)) << xv;
  }
  for (double v : {2.0, 8.0}) {
    EXPECT_TRUE(near(pixel(d.image, L.x.to_pixel(v), L.y.to_pixel(v)), {0, 0, 220, 255}, 10)) << v;
    EXPECT_TRUE(near(pixel(d.image, L.x.to_pixel(v) + 6, L.y.to_pixel(v)), kWhite, 2)) << v;
  }
  // The box's left edge is drawn (black), the margin outside it is not.
  const double mid = L.frame.y + L.frame.height / 2.0;
  EXPECT_TRUE(near(pixel(d.image, L.frame.x, mid), {0, 0, 0, 255}, 60));
  EXPECT_TRUE(near(pixel(d.image, L.frame.x - 3, mid + 0.3 * L.frame.height), kWhite, 2));
  // Text was blended into the left margin: tick labels and the rotated y label.
  int dark = 0;
  for (int y = L.frame.y; y < L.frame.y + L.frame.height; ++y)
    for (int x = 0; x < L.frame.x - 4; ++x) dark += d.image.at(x, y).r < 128;
  EXPECT_GT(dark, 100);
}

TEST(PlotDraw, DashedLinesHaveGapsInTheirPattern) {
  PlotSpec spec = fixed_spec("dashed");
  Series s;
  s.x = {0, 10};
  s.y = {5, 5};
  s.colour = kRed;
  s.line = LineStyle::dashed;
  s.line_px = 3;
  s.dash_px = 16;
  spec.series = {s};
  const Drawn d = draw(spec);
  const double row = d.layout.y.to_pixel(5);
  int red = 0, white = 0;
  const int x0 = d.layout.frame.x + 10, x1 = d.layout.frame.x + d.layout.frame.width - 10;
  for (int x = x0; x < x1; ++x) {
    const Rgba8 c = pixel(d.image, x, row);
    red += near(c, kRed, 30);
    white += near(c, kWhite, 30);
  }
  // Dash 16 px, gap 0.6 x 16: 62 % of the line is dash; round caps lengthen each dash by the
  // width (3 px), edges are anti-aliased, so allow 0.55 .. 0.85.
  const double frac = double(red) / (x1 - x0);
  EXPECT_GT(frac, 0.55);
  EXPECT_LT(frac, 0.85);
  EXPECT_GT(white, (x1 - x0) / 10);
}

TEST(PlotDraw, LogAxisMarkersAndErrorBars) {
  PlotSpec spec = fixed_spec("log");
  spec.y = {"P", AxisScale::log10, 1.0, 100.0, 5};
  Series s;
  s.x = {5};
  s.y = {10};
  s.y_err = {5};  // from 5 to 15
  s.colour = kRed;
  s.line = LineStyle::none;
  s.marker = Marker::square;
  s.marker_px = 12;
  spec.series = {s};
  const Drawn d = draw(spec);
  const PlotLayout& L = d.layout;
  const double cx = L.x.to_pixel(5), cy = L.y.to_pixel(10);
  // y = 10 is half way up a log axis from 1 to 100.
  EXPECT_NEAR(cy, L.frame.y + L.frame.height / 2.0, 1.0);
  EXPECT_TRUE(near(pixel(d.image, cx, cy), kRed, 10));
  // The bar reaches 15 and 5 (log positions), not beyond.
  EXPECT_TRUE(near(pixel(d.image, cx, L.y.to_pixel(14)), kRed, 40));
  EXPECT_TRUE(near(pixel(d.image, cx, L.y.to_pixel(5.5)), kRed, 40));
  EXPECT_TRUE(near(pixel(d.image, cx, L.y.to_pixel(19)), kWhite, 2));
  EXPECT_TRUE(near(pixel(d.image, cx, L.y.to_pixel(3.5)), kWhite, 2));
}

TEST(PlotDraw, OverlayPanelIsTranslucentOverTheFrame) {
  // An overlay panel drawn into part of a frame that is already blue.
  PlotSpec spec = fixed_spec("overlay");
  spec.style = PlotStyle::overlay(200);
  Series s;
  s.x = {0, 10};
  s.y = {5, 5};
  s.colour = {255, 255, 0, 255};
  spec.series = {s};
  PlotFont font;
  const Viewport panel{150, 80, 240, 200};
  const PlotLayout L = layout_plot(spec, panel, font);
  Image image(400, 300);
  for (std::size_t i = 0; i < image.rgba.size(); i += 4)
    image.rgba[i + 2] = 255, image.rgba[i + 3] = 255;
  draw_over_image(image, panel, [&](cairo_t* cr) { draw_plot(cr, spec, L, font); });
  // Outside the panel: untouched blue. Inside, in the frame away from the curve: the dark
  // background at alpha 170/255 over blue, i.e. blue ~ 255 * 85/255 + 20 * 170/255 = 98.
  EXPECT_EQ(image.at(20, 20), (Rgba8{0, 0, 255, 255}));
  EXPECT_EQ(image.at(panel.x - 1, panel.y + 10), (Rgba8{0, 0, 255, 255}));
  EXPECT_EQ(image.at(panel.x + 10, panel.y + panel.height), (Rgba8{0, 0, 255, 255}));
  const Rgba8 c = pixel(image, L.frame.x + 5, L.frame.y + L.frame.height - 8);
  EXPECT_NEAR(c.b, 98, 4);
  EXPECT_LT(c.r, 20);
  EXPECT_EQ(c.a, 255);
  EXPECT_TRUE(near(pixel(image, L.x.to_pixel(5), L.y.to_pixel(5)), {255, 255, 0, 255}, 10));
}

TEST(PlotDraw, StepHistogramRunsFlatOverEachBin) {
  PlotSpec spec = fixed_spec("steps");
  Series h;
  h.x = {0, 5, 10};  // edges
  h.y = {2, 8};
  h.steps = true;
  h.colour = kRed;
  h.line_px = 3;
  spec.series = {h};
  const Drawn d = draw(spec);
  const PlotLayout& L = d.layout;
  const auto at = [&](double x, double y) {
    return pixel(d.image, L.x.to_pixel(x), L.y.to_pixel(y));
  };
  EXPECT_TRUE(near(at(1, 2), kRed, 10));
  EXPECT_TRUE(near(at(4, 2), kRed, 10));
  EXPECT_TRUE(near(at(6, 8), kRed, 10));
  EXPECT_TRUE(near(at(9, 8), kRed, 10));
  EXPECT_TRUE(near(at(5, 5), kRed, 40));  // the riser between the bins
  // Nothing above the first bin or below the second.
  EXPECT_TRUE(near(at(2.5, 5), kWhite, 2));
  EXPECT_TRUE(near(at(7.5, 5), kWhite, 2));
}

TEST(PlotDraw, LongTitlesShrinkOrAreCutToTheirPanel) {
  const std::vector<Viewport> panels = grid_panels(960, 360, 1, 2);
  ASSERT_EQ(panels.size(), 2u);
  EXPECT_EQ(panels[1].x, 480);
  EXPECT_EQ(panels[1].width, 480);
  PlotFont font;
  // Dark pixels in the title band of the left panel, and in the right panel's band left of its
  // own short title (where a spilled left title would land). Both panels have the same layout.
  const auto bands = [&](const std::string& title, int& left, int& right) {
    const PlotSpec l = fixed_spec(title), r = fixed_spec("R");
    const Image im = render_plots({l, r}, panels, 960, 360);
    if (const char* dir = std::getenv("GPF_TEST_PLOT_DIR"))
      write_png(std::filesystem::path(dir) / ("title" + std::to_string(title.size()) + ".png"), im);
    const PlotLayout R = layout_plot(r, panels[1], font);
    left = right = 0;
    // Above the boxes, right of the y tick labels (the top one reaches above the box).
    for (int y = 0; y < R.frame.y - 2; ++y) {
      for (int x = R.frame.x + 2; x < R.frame.x + R.frame.width / 2 - 20; ++x)
        right += im.at(x, y).r < 250;
      for (int x = R.frame.x - panels[1].x + 2; x < panels[1].x; ++x) left += im.at(x, y).r < 200;
    }
  };
  int left = 0, right = 0;
  bands(std::string(50, 'W'), left, right);  // fits at a smaller size
  EXPECT_GT(left, 50);
  EXPECT_EQ(right, 0);
  bands(std::string(400, 'W'), left, right);  // too long even at 6 px: cut
  EXPECT_GT(left, 50);
  EXPECT_EQ(right, 0);
}

TEST(PlotDraw, DegenerateDataStillGivesAFramedPanel) {
  // No data, NaNs, and only zeros on a log axis: finite ranges, a box, no exception.
  PlotSpec spec;
  spec.style = PlotStyle::paper(300);
  spec.y.scale = AxisScale::log10;
  Series empty;
  Series holes;
  holes.x = {0, 1, 2, 3};
  holes.y = {0, std::nan(""), 0, -1};
  holes.y_err = {1, 1, std::nan(""), 1};
  holes.label = "holes";
  spec.series = {empty, holes};
  const AxisRange y = axis_range(spec.y, spec.series, true);
  EXPECT_NEAR(y.lo, 0.1, 1e-12);  // nothing positive: one decade either side of 1
  EXPECT_NEAR(y.hi, 10, 1e-12);
  const AxisRange x = axis_range(Axis{}, {empty}, false);
  EXPECT_DOUBLE_EQ(x.lo, -1);
  EXPECT_DOUBLE_EQ(x.hi, 1);
  const Image im = render_plot(spec, 400, 300);
  PlotFont font;
  const PlotLayout L = layout_plot(spec, {0, 0, 400, 300}, font);
  EXPECT_GT(L.frame.width, 200);
  EXPECT_GT(L.frame.height, 150);
  EXPECT_TRUE(near(im.at(L.frame.x, L.frame.y + L.frame.height / 2), {0, 0, 0, 255}, 60));
}

TEST(PlotDraw, HeatmapCellsFillTheirRectanglesAndMissingCellsLeaveTheFill) {
  PlotSpec spec;
  spec.style = PlotStyle::paper(400);
  spec.title = "heatmap";
  Heatmap h;
  h.columns = 2, h.rows = 2;
  h.values = {0.0, 1.0, std::nan(""), 0.5};  // row 0 (bottom): 0, 1; row 1: missing, 0.5
  h.x0 = 0, h.x1 = 2, h.y0 = 0, h.y1 = 2;
  h.lo = 0, h.hi = 1;
  h.colorbar = "v";
  spec.image = h;
  const Drawn d = draw(spec, 400, 400);
  const PlotLayout& lay = d.layout;
  const Colormap& map = Colormap::viridis();
  const auto at = [&](double x, double y) {
    return d.image.at(int(lay.x.to_pixel(x)), int(lay.y.to_pixel(y)));
  };
  const auto same = [](Rgba8 a, Rgba8 b) {
    return std::abs(a.r - b.r) <= 1 && std::abs(a.g - b.g) <= 1 && std::abs(a.b - b.b) <= 1;
  };
  EXPECT_TRUE(same(at(0.5, 0.5), map.map8(0, 0, 1)));
  EXPECT_TRUE(same(at(1.5, 0.5), map.map8(1, 0, 1)));
  EXPECT_TRUE(same(at(1.5, 1.5), map.map8(0.5, 0, 1)));
  EXPECT_TRUE(same(at(0.5, 1.5), {255, 255, 255, 255}));  // missing: the white fill
  // The axes default to the grid's extent.
  EXPECT_DOUBLE_EQ(lay.x.lo, 0);
  EXPECT_DOUBLE_EQ(lay.x.hi, 2);
  // The colour bar: viridis' ends at its ends.
  const int by = lay.colorbar.y + lay.colorbar.height / 2;
  EXPECT_TRUE(same(d.image.at(lay.colorbar.x, by), to_rgba8(map.at(0.5 / lay.colorbar.width))));
}

// --- legends off the data ------------------------------------------------------------------------

namespace {

// Whether anything of the drawn data comes within `clear` pixels of rectangle r: points along
// every line (every 0.25 px, by half the line's width), markers (by their radius), error bars
// and their caps, and the heatmap's box. Independent of the layout's own bookkeeping: it walks
// the series as draw_plot draws them.
bool data_touches(const PlotSpec& spec, const PlotLayout& L, const Viewport& r, double clear) {
  const auto near_rect = [&](double x, double y, double reach) {
    return x >= r.x - clear - reach && x <= r.x + r.width + clear + reach &&
           y >= r.y - clear - reach && y <= r.y + r.height + clear + reach;
  };
  const auto walk = [&](double x0, double y0, double x1, double y1, double reach) {
    if (!std::isfinite(x0 + y0 + x1 + y1)) return false;
    const int n = 1 + static_cast<int>(4 * std::hypot(x1 - x0, y1 - y0));
    for (int k = 0; k <= n; ++k) {
      const double t = double(k) / n;
      if (near_rect(x0 + t * (x1 - x0), y0 + t * (y1 - y0), reach)) return true;
    }
    return false;
  };
  if (spec.image && r.x < L.frame.x + L.frame.width + clear && L.frame.x < r.x + r.width + clear &&
      r.y < L.frame.y + L.frame.height + clear && L.frame.y < r.y + r.height + clear)
    return true;
  for (const Series& s : spec.series) {
    std::vector<std::array<double, 2>> pts;
    for (std::size_t i = 0; i < s.y.size(); ++i) {
      if (s.steps) {
        if (i + 1 >= s.x.size()) break;
        pts.push_back({L.x.to_pixel(s.x[i]), L.y.to_pixel(s.y[i])});
        pts.push_back({L.x.to_pixel(s.x[i + 1]), L.y.to_pixel(s.y[i])});
      } else {
        pts.push_back({L.x.to_pixel(s.x[i]), L.y.to_pixel(s.y[i])});
      }
    }
    if (s.line != LineStyle::none)
      for (std::size_t i = 1; i < pts.size(); ++i)
        if (walk(pts[i - 1][0], pts[i - 1][1], pts[i][0], pts[i][1], 0.5 * s.line_px)) return true;
    for (std::size_t i = 0; i < s.y.size() && i < s.x.size(); ++i) {
      const double x = L.x.to_pixel(s.x[i]), y = L.y.to_pixel(s.y[i]);
      if (!std::isfinite(x + y)) continue;
      if (s.marker != Marker::none && near_rect(x, y, 0.5 * s.marker_px)) return true;
      if (i < s.y_err.size() && s.y_err[i] > 0) {
        const double cap = 0.5 * std::max(s.marker_px, 4.0 * s.line_px);
        double lo = L.y.to_pixel(s.y[i] - s.y_err[i]);
        if (!std::isfinite(lo)) lo = L.frame.y + L.frame.height;
        const double hi = L.y.to_pixel(s.y[i] + s.y_err[i]);
        if (walk(x, lo, x, hi, cap)) return true;
      }
    }
  }
  return false;
}

Series line_through(std::vector<double> x, std::vector<double> y, const std::string& label,
                    int index) {
  Series s = paper_series(index, 600);
  s.x = std::move(x);
  s.y = std::move(y);
  s.label = label;
  return s;
}

}  // namespace

TEST(PlotLegend, AutomaticLegendsNeverCoverData) {
  PlotFont font;
  std::vector<PlotSpec> cases;
  {
    // Data only low down: the legend finds an empty upper corner inside the box.
    PlotSpec p;
    p.style = PlotStyle::paper(600);
    p.title = "low";
    std::vector<double> x, y;
    for (int i = 0; i <= 40; ++i) x.push_back(i), y.push_back(std::exp(-i / 8.0));
    p.series = {line_through(x, y, "exp(-x/8)", 0)};
    cases.push_back(p);
  }
  {
    // An X through every corner: no corner is free, so the legend goes outside.
    PlotSpec p;
    p.style = PlotStyle::paper(600);
    p.title = "cross";
    p.series = {line_through({0, 10}, {0, 10}, "rising", 0),
                line_through({0, 10}, {10, 0}, "falling", 1)};
    cases.push_back(p);
  }
  {
    // Power-law tails on log-log with markers and long legend texts, as in gpf plot --what
    // tails: points reach into the top left and bottom right, lines across.
    PlotSpec p;
    p.style = PlotStyle::paper(600);
    p.title = "tails";
    p.x = {"|u_x|/σ_x", AxisScale::log10, 0.3, 8.0, 5};
    p.y = {"P(u_x)/P(0)", AxisScale::log10, 1e-6, 3.0, 5};
    for (int k = 0; k < 4; ++k) {
      Series s = paper_series(k, 600);
      s.line = LineStyle::none;
      s.label = "bin " + std::to_string(k + 1) + ", u_x > 0: \u03b1 = 3.1" + std::to_string(k) +
                " \u00b1 0.05";
      for (double u = 0.35; u < 8; u *= 1.12) {
        s.x.push_back(u);
        s.y.push_back(std::min(1.0, std::pow(u, -(2.5 + 0.4 * k))));
      }
      p.series.push_back(s);
    }
    cases.push_back(p);
  }
  {
    // Error bars that reach into the upper corners.
    PlotSpec p;
    p.style = PlotStyle::paper(600);
    p.title = "bars";
    Series s = line_through({0, 1, 2, 3, 4, 5, 6, 7, 8}, {5, 4, 3, 2, 1, 2, 3, 4, 5}, "v", 2);
    s.y_err = {4, 1, 1, 1, 1, 1, 1, 1, 4};
    p.series = {s};
    cases.push_back(p);
  }
  {
    // A heatmap fills the box: the legend goes outside.
    PlotSpec p;
    p.style = PlotStyle::paper(600);
    p.title = "image";
    Heatmap h;
    h.columns = h.rows = 4;
    h.values.assign(16, 0.5);
    h.colorbar = "v";
    p.image = h;
    p.series = {line_through({0.2, 0.8}, {0.2, 0.8}, "phase speed c = 1.23 \u00b1 0.04", 1)};
    cases.push_back(p);
  }
  for (const PlotSpec& spec : cases)
    for (auto [w, h] : {std::pair{800, 600}, {480, 360}, {1600, 1200}}) {
      const PlotLayout L = layout_plot(spec, {0, 0, w, h}, font);
      ASSERT_GT(L.legend.width, 0) << spec.title;
      EXPECT_FALSE(data_touches(spec, L, L.legend, 1.0)) << spec.title << " at " << w << "x" << h;
      // Inside the panel, and off the box when it is outside.
      EXPECT_GE(L.legend.x, 0);
      EXPECT_LE(L.legend.x + L.legend.width, w) << spec.title;
      EXPECT_GE(L.legend.y, 0);
      EXPECT_LE(L.legend.y + L.legend.height, h) << spec.title;
      if (L.legend_outside) {
        const bool apart =
            L.legend.x >= L.frame.x + L.frame.width || L.legend.y + L.legend.height <= L.frame.y;
        EXPECT_TRUE(apart) << spec.title;
      }
      if (spec.title == "low") {
        EXPECT_FALSE(L.legend_outside) << w;
      }
      if (spec.title == "cross" || spec.title == "image") {
        EXPECT_TRUE(L.legend_outside) << spec.title << " " << w;
      }
    }
}

// --- type sized with the image
// ---------------------------------------------------------------------

namespace {

// Rows of the band under the axes box that hold ink of the x tick labels (dark on white).
int x_label_ink_rows(const Image& im, const PlotLayout& L, int tick_px) {
  int rows = 0;
  const int y0 = L.frame.y + L.frame.height + 1;
  for (int y = y0; y < std::min(im.height, y0 + 2 * tick_px); ++y) {
    bool ink = false;
    for (int x = L.frame.x; x < L.frame.x + L.frame.width && !ink; ++x) ink = im.at(x, y).r < 128;
    rows += ink;
  }
  return rows;
}

}  // namespace

TEST(PlotText, TypeGrowsWithTheImageAndNeverFallsBelowItsFloor) {
  // Movie frames: a fraction of the frame's height, with a floor for small frames.
  EXPECT_EQ(PlotStyle::overlay(360).tick_px, kOverlayMinTextPx);
  EXPECT_EQ(PlotStyle::overlay(1080).tick_px, std::lround(1080 * kOverlayTextFraction));
  EXPECT_EQ(PlotStyle::overlay(2160).tick_px, std::lround(2160 * kOverlayTextFraction));
  EXPECT_GE(PlotStyle::overlay(100).legend_px, PlotStyle::overlay(100).min_legend_px);
  EXPECT_GE(PlotStyle::paper(100).tick_px, 9);
  // Drawn: the x tick labels' ink is as tall as their type (digits: 0.73 em), 4 times taller
  // in an image 4 times as tall.
  PlotSpec spec = fixed_spec("");
  spec.x.label.clear();
  int small = 0, large = 0;
  for (int h : {300, 1200}) {
    spec.style = PlotStyle::paper(h);
    PlotFont font;
    const Image im = render_plot(spec, h * 4 / 3, h);
    const PlotLayout L = layout_plot(spec, {0, 0, h * 4 / 3, h}, font);
    const int rows = x_label_ink_rows(im, L, spec.style.tick_px);
    EXPECT_NEAR(rows, 0.73 * spec.style.tick_px, 0.15 * spec.style.tick_px + 1) << h;
    (h == 300 ? small : large) = rows;
  }
  EXPECT_NEAR(double(large) / small, 4.0, 0.6);
}

// --- figure files: SVG, PDF, CSV
// -------------------------------------------------------------------

namespace {

// Whether text is well-formed XML as cairo writes it: a declaration, then elements whose start
// and end tags nest and match, attributes quoted, '&' only in entities, one root.
bool well_formed_xml(const std::string& text, std::string& why) {
  std::vector<std::string> open;
  std::size_t i = 0, roots = 0;
  const auto fail = [&](const std::string& w) {
    why = w + " at byte " + std::to_string(i);
    return false;
  };
  while (i < text.size()) {
    if (text[i] != '<') {
      if (text[i] == '&') {
        const std::size_t semi = text.find(';', i);
        if (semi == std::string::npos || semi - i > 8) return fail("bare &");
      } else if (open.empty() && !std::isspace(static_cast<unsigned char>(text[i]))) {
        return fail("text outside the root");
      }
      ++i;
      continue;
    }
    if (text.compare(i, 5, "<?xml") == 0 || text.compare(i, 2, "<?") == 0) {
      const std::size_t e = text.find("?>", i);
      if (e == std::string::npos) return fail("unclosed declaration");
      i = e + 2;
      continue;
    }
    if (text.compare(i, 4, "<!--") == 0) {
      const std::size_t e = text.find("-->", i);
      if (e == std::string::npos) return fail("unclosed comment");
      i = e + 3;
      continue;
    }
    const bool closing = text.compare(i, 2, "</") == 0;
    std::size_t j = i + (closing ? 2 : 1);
    const std::size_t name_start = j;
    while (j < text.size() && (std::isalnum(static_cast<unsigned char>(text[j])) ||
                               text[j] == ':' || text[j] == '-' || text[j] == '_'))
      ++j;
    const std::string name = text.substr(name_start, j - name_start);
    if (name.empty()) return fail("tag without a name");
    // Attributes: name="value" (or 'value'), until > or />.
    bool empty = false;
    for (;;) {
      while (j < text.size() && std::isspace(static_cast<unsigned char>(text[j]))) ++j;
      if (j >= text.size()) return fail("unclosed tag " + name);
      if (text[j] == '>') {
        ++j;
        break;
      }
      if (text.compare(j, 2, "/>") == 0 && !closing) {
        empty = true;
        j += 2;
        break;
      }
      if (closing) return fail("attribute in an end tag");
      const std::size_t eq = text.find('=', j);
      if (eq == std::string::npos || eq + 1 >= text.size()) return fail("attribute without =");
      const char q = text[eq + 1];
      if (q != '"' && q != '\'') return fail("unquoted attribute in " + name);
      const std::size_t end = text.find(q, eq + 2);
      if (end == std::string::npos) return fail("unclosed attribute in " + name);
      if (text.substr(eq + 2, end - eq - 2).find('<') != std::string::npos)
        return fail("< in an attribute");
      j = end + 1;
    }
    if (closing) {
      if (open.empty() || open.back() != name) return fail("</" + name + "> closes nothing");
      open.pop_back();
    } else if (!empty) {
      if (open.empty()) ++roots;
      open.push_back(name);
    } else if (open.empty()) {
      ++roots;
    }
    i = j;
  }
  if (!open.empty()) return fail("<" + open.back() + "> never closed");
  if (roots != 1) return fail("not one root element");
  return true;
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// Three solid lines of distinct widths, plain axis labels, no title or legend: every label is
// one run of text.
Figure three_lines() {
  PlotSpec spec = fixed_spec("");
  spec.x.label = "x";
  spec.y.label = "y";
  spec.legend = LegendPosition::none;
  for (int k = 0; k < 3; ++k) {
    Series s;
    s.label = "line " + std::to_string(k);
    s.colour = series_colour(k);
    s.line_px = 3.5 + k;
    for (int i = 0; i <= 10; ++i) s.x.push_back(i), s.y.push_back(1 + k + 0.5 * std::sin(i + k));
    spec.series.push_back(s);
  }
  return {{spec}, {{0, 0, 480, 360}}, 480, 360, "test: three lines"};
}

std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The data rows of a CSV (after the comments and the header), split at commas (no quotes in
// these tests).
std::vector<std::vector<std::string>> csv_rows(const std::string& text, std::string* header) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(text);
  std::string line;
  bool seen_header = false;
  while (std::getline(in, line)) {
    if (line.rfind("#", 0) == 0) continue;
    if (!seen_header) {
      if (header) *header = line;
      seen_header = true;
      continue;
    }
    std::vector<std::string> fields;
    std::size_t start = 0;
    for (std::size_t c = line.find(',');; c = line.find(',', start)) {
      fields.push_back(line.substr(start, c == std::string::npos ? std::string::npos : c - start));
      if (c == std::string::npos) break;
      start = c + 1;
    }
    rows.push_back(fields);
  }
  return rows;
}

}  // namespace

TEST(FigureFile, SvgIsWellFormedWithOnePathPerSeriesAndOneTextRunPerLabel) {
  const Figure fig = three_lines();
  const std::string svg = vector_figure(fig, FigureFormat::svg);
  std::string why;
  EXPECT_TRUE(well_formed_xml(svg, why)) << why;
  EXPECT_TRUE(well_formed_xml("<?xml version=\"1.0\"?><a><b x=\"1\"/></a>", why)) << why;
  EXPECT_FALSE(well_formed_xml("<a><b></a></b>", why));  // the checker checks
  EXPECT_FALSE(well_formed_xml("<a x=1></a>", why));
  // The page: 480 x 360 pixels at 0.75 pt.
  EXPECT_NE(svg.find("width=\"360pt\" height=\"270pt\""), std::string::npos) << svg.substr(0, 300);
  // Each series is one stroked path of its own width.
  for (int k = 0; k < 3; ++k)
    EXPECT_EQ(count(svg, "stroke-width:" + fmt::format("{:g}", 3.5 + k) + ";"), 1u) << k;
  // One group of glyphs per label: the tick labels of both axes and the two axis labels.
  PlotFont font;
  const PlotLayout L = layout_plot(fig.specs[0], fig.panels[0], font);
  EXPECT_GE(L.x_ticks.labels.size(), 3u);
  EXPECT_GE(L.y_ticks.labels.size(), 3u);
  EXPECT_EQ(count(svg, "<g style=\"fill:"), L.x_ticks.labels.size() + L.y_ticks.labels.size() + 2);
}

TEST(FigureFile, PdfIsAPdfAndEveryFormatHasItsDataBeside) {
  const Figure fig = three_lines();
  const std::string pdf = vector_figure(fig, FigureFormat::pdf);  // throws on a cairo error
  EXPECT_EQ(pdf.rfind("%PDF-", 0), 0u);
  EXPECT_NE(pdf.find("%%EOF", pdf.size() - 16), std::string::npos);
  EXPECT_NE(pdf.find("/MediaBox [ 0 0 360 270 ]"), std::string::npos);
  EXPECT_THROW(vector_figure(fig, FigureFormat::png), std::invalid_argument);

  const auto dir =
      std::filesystem::temp_directory_path() / ("gpf-figure-file-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  for (const char* name : {"f.png", "f.SVG", "f.pdf"}) {
    const auto path = dir / name;
    write_figure(path, fig);
    ASSERT_TRUE(std::filesystem::exists(path)) << name;
    EXPECT_EQ(read_file(data_path(path)), plot_csv(fig)) << name;
  }
  EXPECT_EQ(read_png(dir / "f.png").width, 480);
  EXPECT_EQ(read_file(dir / "f.SVG").rfind("<?xml", 0), 0u);
  EXPECT_EQ(read_file(dir / "f.pdf").rfind("%PDF-", 0), 0u);
  // Any other extension: refused before anything is written.
  for (const char* name : {"g.jpg", "g", "g.svgz", "g.png.bak"}) {
    try {
      write_figure(dir / name, fig);
      ADD_FAILURE() << name << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(".png, .svg, .pdf"), std::string::npos) << e.what();
    }
    EXPECT_FALSE(std::filesystem::exists(dir / name)) << name;
    EXPECT_FALSE(std::filesystem::exists(data_path(dir / name))) << name;
  }
  EXPECT_EQ(figure_format("a/b.Pdf"), FigureFormat::pdf);
  EXPECT_FALSE(figure_format("a/b.tiff").has_value());
  std::filesystem::remove_all(dir);
}

TEST(FigureFile, CsvHoldsEveryPlottedPointWithItsUnits) {
  Figure fig = three_lines();
  PlotSpec& a = fig.specs[0];
  a.title = "first, panel";
  a.x.label = "t  [\u221a(d/g)]";
  a.series[0].y[3] = std::nan("");  // a gap
  a.series[1].y_err.assign(a.series[1].y.size(), 0.25);
  Series casing = a.series[2];  // a drawing aid: neither label nor name
  casing.label.clear();
  a.series.push_back(casing);
  Series ref;  // named, unlabelled
  ref.name = "reference";
  ref.x = {0, 10};
  ref.y = {2, 2};
  a.series.push_back(ref);
  PlotSpec b = fixed_spec("second");
  Series hist;
  hist.label = "histogram";
  hist.steps = true;
  hist.x = {0, 2, 4};
  hist.y = {1, 3};
  b.series = {hist};
  Heatmap h;
  h.columns = 2, h.rows = 1;
  h.values = {0.5, std::nan("")};
  h.x0 = 0, h.x1 = 4, h.y0 = 0, h.y1 = 2;
  h.colorbar = "area fraction \u03bd";
  b.image = h;
  fig.specs.push_back(b);
  fig.panels.push_back({0, 0, 480, 360});
  const PlotSpec& first = fig.specs[0];
  const std::string csv = plot_csv(fig);
  EXPECT_EQ(csv.rfind("# test: three lines\n", 0), 0u) << csv;
  // Three comment lines, whatever the number of panels: all panels on the third.
  EXPECT_NE(csv.find("\n# panel 1 \"first, panel\": x = t [\u221a(d/g)], y = y [1]; panel 2 "
                     "\"second\": x = x [1], y = P(u_x) [1], value = area fraction \u03bd [1]\n"
                     "panel,series,"),
            std::string::npos)
      << csv;
  std::size_t comment_lines = 0;
  for (std::size_t at = 0; at < csv.size() && csv[at] == '#'; at = csv.find('\n', at) + 1)
    ++comment_lines;
  EXPECT_EQ(comment_lines, 3u) << csv;
  std::string header;
  const auto rows = csv_rows(csv, &header);
  EXPECT_EQ(header, "panel,series,x,y,y_err,value");
  // 3 x 11 points, the reference's 2, the histogram's 2 bins, one image cell (NaN left out).
  ASSERT_EQ(rows.size(), 33u + 2u + 2u + 1u);
  for (const auto& r : rows) ASSERT_EQ(r.size(), 6u);
  for (std::size_t k = 0; k < 3; ++k)
    for (std::size_t i = 0; i <= 10; ++i) {
      const auto& r = rows[k * 11 + i];
      EXPECT_EQ(r[0], "1");
      EXPECT_EQ(r[1], "line " + std::to_string(k));
      EXPECT_DOUBLE_EQ(std::stod(r[2]), first.series[k].x[i]);
      if (k == 0 && i == 3) {
        EXPECT_EQ(r[3], "");  // NaN: empty
      } else {
        EXPECT_NEAR(std::stod(r[3]), first.series[k].y[i], 1e-9);
      }
      EXPECT_EQ(r[4], k == 1 ? "0.25" : "");
    }
  EXPECT_EQ(rows[33][1], "reference");
  EXPECT_EQ(rows[35][0], "2");
  EXPECT_EQ(rows[35][1], "histogram");
  EXPECT_EQ(rows[35][2], "1");  // bin centres
  EXPECT_EQ(rows[36][2], "3");
  EXPECT_EQ(rows[36][3], "3");
  const auto& cell = rows[37];
  EXPECT_EQ(cell[1], "area fraction \u03bd");
  EXPECT_EQ(cell[2], "1");  // the first cell's centre
  EXPECT_EQ(cell[3], "1");
  EXPECT_EQ(cell[5], "0.5");
  // A label with a comma is quoted.
  fig.specs[0].series[0].label = "a, b";
  EXPECT_NE(plot_csv(fig).find("1,\"a, b\",0,"), std::string::npos);
}
