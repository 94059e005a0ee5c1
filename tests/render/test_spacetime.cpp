// The space-time diagram: exact column area fractions, a density step that shows as a stripe,
// and the image's colours; and the overlay window's statistics and panel placement.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <numbers>
#include <random>
#include <vector>

#include "render/frame/colormap.hpp"
#include "render/frame/frame_renderer.hpp"
#include "render/frame/spacetime.hpp"
#include "render/frame/text.hpp"
#include "render/frame/window_stats.hpp"
#include "render/output/png_writer.hpp"
#include "render/plot/overlay.hpp"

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

// Disks on a square lattice of spacing 1 filling x in [x0, x1) and y in (0, W), c_x = u.
struct Lattice {
  std::vector<double> x, y, vx, vy;
  Lattice(double x0, double x1, double W, double u = 0) {
    for (double a = x0 + 0.5; a < x1; a += 1)
      for (double b = 0.5; b < W; b += 1) {
        x.push_back(a);
        y.push_back(b);
        vx.push_back(u);
        vy.push_back(0);
      }
  }
  FrameState state(double t, double L, double W) const { return {t, L, W, true, x, y, vx, vy}; }
};

}  // namespace

TEST(Spacetime, ADiskAcrossColumnsIsSharedExactlyAndWrapsPeriodically) {
  // One disk at x = 0.2 of a channel 10 long, columns 1 wide: part of it lies across x = 0, in
  // the last column. Areas must sum to the disk's, pi/4, whatever the split.
  const std::vector<double> x = {0.2}, y = {0.5}, v = {0};
  const FrameState s{0, 10, 1, true, x, y, v, v};
  const std::vector<double> nu = band_area_fraction(s, 0, 1, 10, 0);
  double total = 0;
  for (double a : nu) total += a;
  EXPECT_NEAR(total, std::numbers::pi / 4, 1e-12);  // cells are 1 x 1
  EXPECT_GT(nu[9], 0.0);                            // the part left of x = 0
  EXPECT_GT(nu[0], nu[9]);
  EXPECT_EQ(nu[1], 0.0);
  // Half of a disk centred on a boundary falls on each side.
  const std::vector<double> xb = {3.0};
  const FrameState sb{0, 10, 1, true, xb, y, v, v};
  const std::vector<double> half = band_area_fraction(sb, 0, 1, 10, 0);
  EXPECT_NEAR(half[2], std::numbers::pi / 8, 1e-12);
  EXPECT_NEAR(half[3], std::numbers::pi / 8, 1e-12);
  // An offset moves the columns: x - 1 puts it on the boundary of columns 1 and 2.
  const std::vector<double> moved = band_area_fraction(sb, 0, 1, 10, 1.0);
  EXPECT_NEAR(moved[1], std::numbers::pi / 8, 1e-12);
}

TEST(Spacetime, ADensityStepShowsAsAStripeAtItsPlace) {
  const double L = 40, W = 6;
  SpacetimeOptions o;
  o.bins = 6;
  o.bin_lo = 2, o.bin_hi = 5;
  o.columns = 40;
  SpacetimeDiagram d(o, L, W);
  // Disks only in x in [10, 20): every row has nu = pi/4 there (a square lattice of spacing 1)
  // and 0 elsewhere; rows at t = 0, 1, ..., 9.
  const Lattice dense(10, 20, W);
  for (int k = 0; k < 10; ++k) d.add(dense.state(k, L, W));
  ASSERT_EQ(d.rows(), 10u);
  for (std::size_t r = 0; r < d.rows(); ++r)
    for (int c = 0; c < 40; ++c) {
      // Columns 10 ... 19 hold whole disks only (centres at c + 0.5); bins 2-5 hold 4 disks
      // per column, 4 x pi/4 over 1 x 4.
      const double want = c >= 10 && c < 20 ? std::numbers::pi / 4 : 0.0;
      ASSERT_NEAR(d.value(r, c), want, 1e-12) << r << " " << c;
    }
  // The image: inside the stripe the map's colour at pi/4, outside its colour at 0.
  Font font(kDefaultFontPath);
  SpacetimeDiagram::Style st;
  st.width = 400, st.height = 300;
  const Image img = d.draw(font, Colormap::viridis(), st);
  ASSERT_EQ(img.width, 400);
  const SpacetimeDiagram::Plot p = SpacetimeDiagram::plot_rect(st);
  const Rgba8 in = Colormap::viridis().map8(std::numbers::pi / 4, st.lo, st.hi);
  const Rgba8 out = Colormap::viridis().map8(0, st.lo, st.hi);
  const int mid_y = p.y + p.height / 2;
  EXPECT_EQ(img.at(p.x + p.width * 15 / 40, mid_y), in);   // x = 15
  EXPECT_EQ(img.at(p.x + p.width * 30 / 40, mid_y), out);  // x = 30
  EXPECT_EQ(img.at(p.x + p.width * 5 / 40, p.y + 2), out);
  EXPECT_EQ(img.at(p.x + p.width * 15 / 40, p.y + p.height - 2), in);
}

TEST(Spacetime, RowsRestoreAndBadBandsAreRefused) {
  SpacetimeOptions o;
  o.bins = 4, o.bin_lo = 1, o.bin_hi = 4, o.columns = 5;
  SpacetimeDiagram d(o, 10, 4);
  EXPECT_THROW(d.restore({1.0}, {1, 2, 3}), std::invalid_argument);
  d.restore({1.0, 2.0}, std::vector<double>(10, 0.5));
  EXPECT_EQ(d.rows(), 2u);
  o.bin_hi = 5;
  EXPECT_THROW(SpacetimeDiagram(o, 10, 4), std::invalid_argument);
}

TEST(Spacetime, AutoRangeIgnoresAFewOutliersAndNeverCollapses) {
  SpacetimeOptions o;
  o.bins = 4, o.bin_lo = 1, o.bin_hi = 4, o.columns = 100;
  SpacetimeDiagram d(o, 100, 4);
  // 10 rows: values spread evenly over [0.4, 0.5], plus 5 empty and 5 close-packed cells (1 %).
  std::vector<double> values(1000), times(10);
  for (int k = 0; k < 1000; ++k) values[k] = 0.4 + 0.1 * (k % 990) / 989.0;
  for (int k = 990; k < 995; ++k) values[k] = 0;
  for (int k = 995; k < 1000; ++k) values[k] = 0.9;
  for (int r = 0; r < 10; ++r) times[r] = r;
  d.restore(times, values);
  const auto [lo, hi] = d.auto_range();
  // The 1st and 99th percentiles sit just inside the even spread (0.5 % of it from each end,
  // with the outliers counted), far from 0 and 0.9.
  EXPECT_GT(lo, 0.4);
  EXPECT_LT(lo, 0.402);
  EXPECT_GT(hi, 0.498);
  EXPECT_LE(hi, 0.5);
  // A uniform diagram still gets a usable range around its value.
  d.restore(times, std::vector<double>(1000, 0.6));
  const auto [flat_lo, flat_hi] = d.auto_range();
  EXPECT_NEAR(flat_lo, 0.59, 1e-12);
  EXPECT_NEAR(flat_hi, 0.61, 1e-12);
}

TEST(Window, ProfilesAreExactForAKnownFlowAndOldFramesDropOut) {
  WindowOptions o;
  o.bins = 4;
  o.frames = 2;
  WindowStats w(o);
  const double L = 10, W = 4;
  // Bin b holds 10 disks with c_x = b + 1 and u_x = +-0.5 alternately; u_y = +-1.
  std::vector<double> x, y, vx, vy;
  for (int b = 0; b < 4; ++b)
    for (int i = 0; i < 10; ++i) {
      x.push_back(i + 0.5);
      y.push_back(b + 0.5);
      vx.push_back(b + 1 + (i % 2 ? 0.5 : -0.5));
      vy.push_back(i % 2 ? 1 : -1);
    }
  w.add({0, L, W, true, x, y, vx, vy});
  const std::vector<double> ux = w.Ux(), T = w.T(), nu = w.nu(L, W);
  for (int b = 0; b < 4; ++b) {
    EXPECT_DOUBLE_EQ(ux[b], b + 1);
    EXPECT_DOUBLE_EQ(T[b], 0.5 * (0.25 + 1));
    EXPECT_NEAR(nu[b], 10 * std::numbers::pi / 4 / (L * 1), 1e-12);
  }
  // Two more frames with everything 2x faster: the first frame has left the window of 2.
  for (double& v : vx) v *= 2;
  w.add({1, L, W, true, x, y, vx, vy});
  w.add({2, L, W, true, x, y, vx, vy});
  EXPECT_EQ(w.frames(), 2u);
  EXPECT_DOUBLE_EQ(w.Ux()[3], 8.0);
  // save / restore gives the same statistics.
  WindowStats copy(o);
  copy.restore(w.save());
  EXPECT_EQ(copy.Ux(), w.Ux());
  EXPECT_EQ(copy.T(), w.T());
  EXPECT_THROW(copy.restore({1, 2}), std::invalid_argument);
}

TEST(Window, PdfOfGaussianVelocitiesFollowsTheGaussianWithPZeroOne) {
  WindowOptions o;
  o.bins = 1;
  o.frames = 100;
  o.pdf_bins = {1};
  WindowStats w(o);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g(0.0, 0.3);
  std::vector<double> x(2000, 1.0), y(2000, 0.5), vx(2000), vy(2000);
  for (int f = 0; f < 20; ++f) {
    for (std::size_t i = 0; i < vx.size(); ++i) vx[i] = 2 + g(rng), vy[i] = g(rng);
    w.add({double(f), 10, 1, true, x, y, vx, vy});
  }
  const Pdf p = w.pdf(1, 0, 41, 5);
  ASSERT_EQ(p.p.size(), 41u);
  EXPECT_EQ(p.samples, 40000u);
  EXPECT_NEAR(p.sigma, 0.3, 0.01);  // 40000 samples: sigma to ~0.4 %
  EXPECT_DOUBLE_EQ(p.p[20], 1.0);   // P(0) = 1 by construction
  // Near u = +-sigma (bins 16 and 24 hold z in [-1.10, -0.85) and [0.85, 1.10)): the Gaussian's
  // mean over the bin, about 0.55; with ~2000 counts per bin the noise is ~3 % of it.
  for (int i : {16, 24}) {
    const double a = p.edges[i], b = p.edges[i + 1];
    const double mean = std::sqrt(std::numbers::pi / 2) *
                        (std::erf(b / std::sqrt(2)) - std::erf(a / std::sqrt(2))) / (b - a);
    const double centre_mean = std::sqrt(std::numbers::pi / 2) *
                               (2 * std::erf(p.edges[21] / std::sqrt(2))) /
                               (p.edges[21] - p.edges[20]);
    EXPECT_NEAR(p.p[i], mean / centre_mean, 0.05) << i;
  }
  EXPECT_TRUE(w.pdf(2, 0).p.empty());  // a bin not asked for
}

TEST(Panels, StackedPanelsFillTheSideColumnWithoutOverlapAndPlacedOnesSitAtTheirFractions) {
  std::vector<Panel> panels(3);
  panels[0].kind = PanelKind::pdf_ux;
  panels[1].kind = PanelKind::Ux;
  panels[2].kind = PanelKind::T;
  panels[2].at_auto = false;
  panels[2].at[0] = 0.1, panels[2].at[1] = 0.5, panels[2].at[2] = 0.25, panels[2].at[3] = 0.3;
  EXPECT_DOUBLE_EQ(side_fraction(panels), kSideFraction);
  const Viewport side{1344, 60, 556, 1000};
  const std::vector<Viewport> v = place_panels(panels, 1920, 1080, side);
  ASSERT_EQ(v.size(), 3u);
  for (int i : {0, 1}) {
    EXPECT_EQ(v[i].x, side.x);
    EXPECT_EQ(v[i].width, side.width);
    EXPECT_GE(v[i].y, side.y);
    EXPECT_LE(v[i].y + v[i].height, side.y + side.height);
    EXPECT_LE(v[i].height, side.width * 3 / 4);  // not taller than wide
  }
  EXPECT_LT(v[0].y + v[0].height, v[1].y);  // in order, apart
  EXPECT_EQ(v[2].x, 192);
  EXPECT_EQ(v[2].y, 540);
  EXPECT_EQ(v[2].width, 480);
  EXPECT_EQ(v[2].height, 324);
  // Only placed panels: no side column.
  panels.erase(panels.begin(), panels.begin() + 2);
  EXPECT_EQ(side_fraction(panels), 0.0);
}

TEST(Panels, ARenderedPanelCoversItsViewportAndNothingElse) {
  // The same frame with and without a positioned panel: pixels change inside the panel's
  // rectangle (its translucent background and curves) and nowhere outside it.
  FrameOptions o;
  o.width = 320, o.height = 180;
  o.field = ColorBy::cx;
  std::unique_ptr<FrameRenderer> r;
  try {
    r = std::make_unique<FrameRenderer>(o);
  } catch (const GlError& e) {
    GTEST_SKIP() << e.what();
  }
  const Lattice l(0, 30, 6, 1.0);
  std::vector<double> vx = l.vx;
  for (std::size_t i = 0; i < vx.size(); ++i) vx[i] += 0.1 * std::sin(double(i));
  const FrameState s{1, 30, 6, true, l.x, l.y, vx, l.vy};
  const Image plain = r->render(s, "t = 1");
  Panel p;
  p.kind = PanelKind::Ux;
  p.at_auto = false;
  p.at[0] = 0.5, p.at[1] = 0.25, p.at[2] = 0.4, p.at[3] = 0.5;
  OverlayOptions oo;
  oo.panels = {p};
  oo.length = 30, oo.width = 6;
  OverlayPainter painter(oo);
  WindowOptions wo;
  wo.bins = 6;
  WindowStats w(wo);
  w.add(s);
  painter.set_window(&w);
  const Image with = r->render(s, "t = 1", 0, &painter);
  ASSERT_EQ(painter.viewports().size(), 1u);
  const Viewport v = painter.viewports()[0];
  EXPECT_EQ(v.x, 160);
  EXPECT_EQ(v.y, 45);
  EXPECT_EQ(v.width, 128);
  EXPECT_EQ(v.height, 90);
  std::size_t inside = 0, changed_inside = 0, changed_outside = 0;
  for (int y = 0; y < with.height; ++y)
    for (int x = 0; x < with.width; ++x) {
      const bool in = x >= v.x && x < v.x + v.width && y >= v.y && y < v.y + v.height;
      const bool changed = !(with.at(x, y) == plain.at(x, y));
      inside += in;
      (in ? changed_inside : changed_outside) += changed;
      if (!in && changed && changed_outside < 5) ADD_FAILURE() << "changed at " << x << "," << y;
    }
  EXPECT_EQ(changed_outside, 0u);
  // The background darkens every pixel that was not already near black.
  EXPECT_GT(changed_inside, inside / 2);
}

namespace {

// The tallest run of consecutive rows holding light text (the panels' type is light grey on
// their dark background) within the top `band` rows of viewport v: the height of the title's
// ink, ascenders to descenders.
int title_ink_height(const Image& im, const Viewport& v, int band) {
  int best = 0, run = 0;
  for (int y = v.y; y < std::min(v.y + band, v.y + v.height); ++y) {
    bool ink = false;
    for (int x = v.x; x < v.x + v.width && !ink; ++x) {
      const Rgba8 c = im.at(x, y);
      ink = c.r > 170 && c.g > 170 && c.b > 170;
    }
    run = ink ? run + 1 : 0;
    best = std::max(best, run);
  }
  return best;
}

}  // namespace

TEST(Panels, TypeInFourStackedPanelsIsSizedFromTheFrameWithAFloorAndIsDeterministic) {
  // The four panels of scenes/plug-movie.toml in the side column, at 640x360 and at 1080p: the
  // titles' ink is at least the floor's size at 360p and grows with the frame above it; the
  // same frame drawn again is the same bytes.
  std::vector<Panel> panels(4);
  panels[0].kind = PanelKind::pdf_ux, panels[0].bins = {1, 9};
  panels[1].kind = PanelKind::pdf_uy, panels[1].bins = {1, 9};
  panels[2].kind = PanelKind::Ux;
  panels[3].kind = PanelKind::T;
  const Lattice l(0, 30, 6, 1.0);
  std::vector<double> vx = l.vx, vy = l.vy;
  for (std::size_t i = 0; i < vx.size(); ++i)
    vx[i] += 0.3 * std::sin(1.7 * i), vy[i] += 0.3 * std::cos(2.3 * i);
  const FrameState s{1, 30, 6, true, l.x, l.y, vx, vy};
  int ink[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    FrameOptions o;
    o.width = k == 0 ? 640 : 1920;
    o.height = k == 0 ? 360 : 1080;
    o.side_fraction = side_fraction(panels);
    std::unique_ptr<FrameRenderer> r;
    try {
      r = std::make_unique<FrameRenderer>(o);
    } catch (const GlError& e) {
      GTEST_SKIP() << e.what();
    }
    OverlayOptions oo;
    oo.panels = panels;
    oo.length = 30, oo.width = 6;
    OverlayPainter painter(oo);
    WindowOptions wo;
    wo.bins = 6;
    wo.pdf_bins = {1, 9};
    WindowStats w(wo);
    w.add(s);
    painter.set_window(&w);
    const Image im = r->render(s, "t = 1", 0, &painter);
    // Deterministic: the same frame again, also with a new painter, is the same pixels.
    EXPECT_TRUE(r->render(s, "t = 1", 0, &painter).rgba == im.rgba);
    OverlayPainter again(oo);
    again.set_window(&w);
    EXPECT_TRUE(r->render(s, "t = 1", 0, &again).rgba == im.rgba);
    if (const char* dir = std::getenv("GPF_TEST_PLOT_DIR"))
      write_png(std::filesystem::path(dir) / ("panels-" + std::to_string(o.height) + ".png"), im);
    const PlotStyle style = PlotStyle::overlay(o.height);
    for (const Viewport& v : painter.viewports()) {
      const int h = title_ink_height(im, v, style.padding + style.title_px * 3 / 2);
      // DejaVu's parentheses span about 1.1 em; a title cut away would leave no ink at all.
      EXPECT_GE(h, style.title_px * 8 / 10) << o.height;
      ink[k] = std::max(ink[k], h);
    }
  }
  EXPECT_GE(PlotStyle::overlay(360).title_px, kOverlayMinTextPx);
  EXPECT_GT(double(ink[1]) / ink[0], 1.6);
}
