// Plot panels: tick values, axis ranges and mappings (pure), and drawn panels whose curves and
// heatmap cells must land on the pixels the layout's mapping predicts.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "render/output/png_writer.hpp"
#include "render/plot/plot.hpp"

using namespace gpf::render;
using gpf::CameraKind;
using gpf::ColorBy;
using gpf::ColormapChoice;
using gpf::GlBackend;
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

struct Drawn {
  Image image;
  PlotLayout layout;
};

bool draw(const PlotSpec& spec, Drawn& out, std::string& why, int w = 480, int h = 360) {
  try {
    out.image = render_plot(spec, w, h);
    // To look at the panels: GPF_TEST_PLOT_DIR=/tmp/x build/test_render --gtest_filter='Plot*'
    if (const char* dir = std::getenv("GPF_TEST_PLOT_DIR"))
      write_png(std::filesystem::path(dir) / (spec.title + ".png"), out.image);
    Font font(kDefaultFontPath);
    out.layout = layout_plot(spec, {0, 0, w, h}, font);
    return true;
  } catch (const GlError& e) {
    why = e.what();
    return false;
  }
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
  Drawn d;
  std::string why;
  if (!draw(spec, d, why)) GTEST_SKIP() << why;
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
  Drawn d;
  std::string why;
  if (!draw(spec, d, why)) GTEST_SKIP() << why;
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
  Drawn d;
  std::string why;
  if (!draw(spec, d, why)) GTEST_SKIP() << why;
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
  std::unique_ptr<GlContext> ctx;
  try {
    ctx = GlContext::create(GlBackend::automatic, 400, 300);
  } catch (const GlError& e) {
    GTEST_SKIP() << e.what();
  }
  Font font(kDefaultFontPath);
  const Viewport panel{150, 80, 240, 200};
  const PlotLayout L = layout_plot(spec, panel, font);
  Image image;
  {
    PlotPass pass(*ctx);
    ctx->clear({0, 0, 255, 255});
    pass.draw(spec, L);
    ctx->read_pixels(image);
  }
  draw_plot_text(image, font, spec, L);
  // Outside the panel: untouched blue. Inside, in the frame away from the curve: the dark
  // background at alpha 170/255 over blue, i.e. blue ~ 255 * 85/255 + 20 * 170/255 = 98.
  EXPECT_EQ(image.at(20, 20), (Rgba8{0, 0, 255, 255}));
  const Rgba8 c = pixel(image, L.frame.x + 5, L.frame.y + L.frame.height - 8);
  EXPECT_NEAR(c.b, 98, 4);
  EXPECT_LT(c.r, 20);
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
  Drawn d;
  std::string why;
  if (!draw(spec, d, why)) GTEST_SKIP() << why;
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
  Font font(kDefaultFontPath);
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
  try {
    bands(std::string(50, 'W'), left, right);  // fits at a smaller size
  } catch (const GlError& e) {
    GTEST_SKIP() << e.what();
  }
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
  Image im;
  try {
    im = render_plot(spec, 400, 300);
  } catch (const GlError& e) {
    GTEST_SKIP() << e.what();
  }
  Font font(kDefaultFontPath);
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
  Drawn d;
  std::string why;
  if (!draw(spec, d, why, 400, 400)) GTEST_SKIP() << why;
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
