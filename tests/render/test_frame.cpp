// Complete frames (disks, colour bar, caption), the fields that colour them, and text. Every
// frame here is drawn from a synthetic state, so the expected colours are known in advance.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "render/frame/colorbar.hpp"
#include "render/frame/fields.hpp"
#include "render/frame/frame_renderer.hpp"
#include "render/frame/text.hpp"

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

bool near(Rgba8 a, Rgba8 b, int tol) {
  return std::abs(a.r - b.r) <= tol && std::abs(a.g - b.g) <= tol && std::abs(a.b - b.b) <= tol;
}

std::string str(Rgba8 c) {
  return "(" + std::to_string(c.r) + "," + std::to_string(c.g) + "," + std::to_string(c.b) + ")";
}

// A 20 x 10 channel with walls, one disk per unit cell of a square lattice, c_x rising along x
// from 0 to scale; disk 0 sits at (10.5, 5.5) with c_x = 0.5 whatever the scale.
struct Synthetic {
  std::vector<double> x, y, vx, vy;
  explicit Synthetic(double scale) {
    for (int i = 0; i < 20; ++i)
      for (int j = 0; j < 10; ++j) {
        x.push_back(i + 0.5);
        y.push_back(j + 0.5);
        vx.push_back(scale * i / 19.0);
        vy.push_back(0.1 * (j % 3));
      }
    std::swap(x[0], x[10 * 10 + 5]);
    std::swap(y[0], y[10 * 10 + 5]);
    vx[10 * 10 + 5] = vx[0];
    vx[0] = 0.5;
  }
  FrameState state() const { return {1.0, 20.0, 10.0, true, x, y, vx, vy}; }
};

std::unique_ptr<FrameRenderer> make(FrameOptions o, std::string& why) {
  try {
    return std::make_unique<FrameRenderer>(o);
  } catch (const GlError& e) {
    why = e.what();
    return nullptr;
  }
}

FrameOptions small(ColorBy f) {
  FrameOptions o;
  o.width = 480;
  o.height = 270;
  o.field = f;
  return o;
}

}  // namespace

TEST(Frame, ColourBarEndsHaveTheMapsEndColours) {
  std::string why;
  auto r = make(small(ColorBy::cx), why);
  if (!r) GTEST_SKIP() << why;
  const Synthetic s(1.0);
  const Image& img = r->render(s.state(), "caption");
  ASSERT_EQ(img.width, 480);
  ASSERT_EQ(img.height, 270);
  const Viewport bar = r->layout().bar;
  ASSERT_GT(bar.width, 50);
  const int mid = bar.y + bar.height / 2;
  const Colormap& map = r->colormap();
  EXPECT_EQ(map.name(), "viridis");  // cx is not a fluctuation: sequential map under "auto"
  const Rgba8 lo = map.map8(r->range_lo(), r->range_lo(), r->range_hi());
  const Rgba8 hi = map.map8(r->range_hi(), r->range_lo(), r->range_hi());
  EXPECT_TRUE(near(img.at(bar.x, mid), lo, 3)) << str(img.at(bar.x, mid)) << " vs " << str(lo);
  EXPECT_TRUE(near(img.at(bar.x + bar.width - 1, mid), hi, 3))
      << str(img.at(bar.x + bar.width - 1, mid)) << " vs " << str(hi);
  EXPECT_FALSE(near(lo, hi, 30));
  EXPECT_EQ(r->layout().strips.size(), 1u);  // a channel of L/W = 2 fits whole
  // Just outside the bar's ends is background again: the gradient fills exactly the bar.
  EXPECT_EQ(img.at(bar.x - 2, mid), kFrameBackground);
  EXPECT_EQ(img.at(bar.x + bar.width + 1, mid), kFrameBackground);
}

TEST(Frame, CaptionAndColourBarTitleAreDrawn) {
  std::string why;
  auto r = make(small(ColorBy::ux), why);
  if (!r) GTEST_SKIP() << why;
  const Synthetic s(1.0);
  const Image& img = r->render(s.state(), frame_caption(12.5, "\u221a(d/g)", 340, 0.9, 0.56, 0.9));
  int lit = 0;
  const Viewport c = r->layout().caption;
  for (int y = c.y; y < c.y + c.height; ++y)
    for (int x = c.x; x < c.x + c.width; ++x) lit += !(img.at(x, y) == kFrameBackground);
  EXPECT_GT(lit, 200) << "caption box looks empty";

  // The title, drawn alone on the background at the same place, gives the same pixels.
  const Viewport t = r->layout().bar_title;
  ASSERT_GT(t.width, 20);
  const auto alone = [&](const std::string& text) {
    Image ref(img.width, img.height);
    fill_rect(ref, {0, 0, ref.width, ref.height}, kFrameBackground);
    const TextExtent e = r->font().measure(text, r->layout().caption_px);
    r->font().draw(ref, t.x, t.y + e.ascent, text, r->layout().caption_px,
                   Rgba8{235, 235, 235, 255});
    return ref;
  };
  const auto same_in_box = [&](const Image& ref) {
    int lit_box = 0;
    for (int y = t.y; y < t.y + t.height; ++y)
      for (int x = t.x; x < t.x + t.width; ++x) {
        if (!(img.at(x, y) == ref.at(x, y))) return false;
        lit_box += !(img.at(x, y) == kFrameBackground);
      }
    return lit_box > 50;
  };
  EXPECT_NE(r->bar_title().find("u_x"), std::string::npos);
  EXPECT_NE(r->bar_title().find("\u221a(g d)"), std::string::npos);
  EXPECT_TRUE(same_in_box(alone(r->bar_title())));
  EXPECT_FALSE(same_in_box(alone("fluctuating velocity u_y")));
}

TEST(Frame, AutomaticRangeIsFixedByTheFirstFrame) {
  std::string why;
  auto r = make(small(ColorBy::cx), why);
  if (!r) GTEST_SKIP() << why;
  const Synthetic first(1.0), second(3.0);
  const Image a = r->render(first.state(), "");
  const double lo = r->range_lo(), hi = r->range_hi();
  EXPECT_NEAR(lo, 0.02, 0.03);  // 2 % and 98 % of c_x uniform in [0, 1]
  EXPECT_NEAR(hi, 0.98, 0.03);
  const Mapping m = r->layout().mapping;
  const int px = static_cast<int>(m.px(10.5)), py = static_cast<int>(m.py(5.5));
  const Rgba8 expected = r->colormap().map8(0.5, lo, hi);
  EXPECT_TRUE(near(a.at(px, py), expected, 2)) << str(a.at(px, py));
  const Image b = r->render(second.state(), "");
  EXPECT_EQ(r->range_lo(), lo);
  EXPECT_EQ(r->range_hi(), hi);
  EXPECT_EQ(b.at(px, py), a.at(px, py)) << str(b.at(px, py)) << " vs " << str(a.at(px, py));
  // Its neighbour's c_x did triple, and its colour shows it: the frames do differ.
  const int qx = static_cast<int>(m.px(15.5));
  EXPECT_FALSE(near(b.at(qx, py), a.at(qx, py), 10));
}

TEST(Frame, LongChannelIsDrawnInStripsThatContinueEachOther) {
  // 200 x 5 with walls in 480 x 270: one strip would make a disk 2 px wide.
  std::vector<double> x, y, vx, vy;
  for (int i = 0; i < 100; ++i) {
    x.push_back(2.0 * i + 1);
    y.push_back(2.5);
    vx.push_back(i < 75 ? 0.0 : 1.0);  // the disks at x >= 151 are at the top of the range
    vy.push_back(0);
  }
  FrameOptions o = small(ColorBy::cx);
  o.range_auto = false;
  o.range_lo = 0;
  o.range_hi = 1;
  std::string why;
  auto r = make(o, why);
  if (!r) GTEST_SKIP() << why;
  const Image& img = r->render(FrameState{0, 200, 5, true, x, y, vx, vy}, "");
  const FrameLayout& l = r->layout();
  const int k = static_cast<int>(l.strips.size());
  ASSERT_GT(k, 1);
  EXPECT_GT(l.strip_mappings[0].scale, 480.0 / 200 * 1.5);  // larger than in one strip
  for (int i = 1; i < k; ++i) EXPECT_GT(l.strips[i].y, l.strips[i - 1].y);  // top to bottom
  const Rgba8 low = r->colormap().map8(0, 0, 1), high = r->colormap().map8(1, 0, 1);
  // Disk 80 at x = 161 and disk 10 at x = 21, each in the strip that holds its x.
  for (auto [xi, colour] : {std::pair{161.0, high}, std::pair{21.0, low}}) {
    const int i = static_cast<int>(xi / (200.0 / k));
    const Mapping& m = l.strip_mappings[i];
    const int px = static_cast<int>(m.px(xi)), py = static_cast<int>(m.py(2.5));
    EXPECT_TRUE(near(img.at(px, py), colour, 2)) << "x = " << xi << ": " << str(img.at(px, py));
  }
}

TEST(Frame, FixedRangeFromTheOptions) {
  std::string why;
  FrameOptions o = small(ColorBy::cx);
  o.range_auto = false;
  o.range_lo = -1;
  o.range_hi = 4;
  o.colormap = ColormapChoice::coolwarm;
  auto r = make(o, why);
  if (!r) GTEST_SKIP() << why;
  r->render(Synthetic(1.0).state(), "");
  EXPECT_EQ(r->range_lo(), -1);
  EXPECT_EQ(r->range_hi(), 4);
  EXPECT_EQ(r->colormap().name(), "coolwarm");
}

TEST(Frame, ExtremeFrameSizesStillDrawTheChannel) {
  for (auto [w, h] : {std::pair{16, 16}, std::pair{16, 2048}, std::pair{2048, 16}}) {
    FrameOptions o = small(ColorBy::speed);
    o.width = w;
    o.height = h;
    std::string why;
    auto r = make(o, why);
    if (!r) GTEST_SKIP() << why;
    const Image& img = r->render(Synthetic(1.0).state(), "caption");
    EXPECT_EQ(img.width, w);
    EXPECT_EQ(img.height, h);
    EXPECT_GE(r->layout().channel.width, 1) << w << "x" << h;
  }
}

TEST(Frame, MissingFontIsOneErrorNamingThePath) {
  FrameOptions o = small(ColorBy::ux);
  o.font = "/nonexistent/fonts/DejaVuSans.ttf";
  try {
    FrameRenderer r(o);
    FAIL() << "no error for a missing font";
  } catch (const FontError& e) {
    EXPECT_NE(std::string(e.what()).find("font not found: /nonexistent/fonts/DejaVuSans.ttf"),
              std::string::npos)
        << e.what();
  }
}

TEST(Text, WiderStringsMeasureWiderAndDrawInsideTheirExtent) {
  Font font(kDefaultFontPath);
  const TextExtent a = font.measure("t = 1", 20), b = font.measure("t = 1000000", 20);
  EXPECT_GT(b.width, a.width + 30);
  EXPECT_GT(a.ascent, 10);
  Image img(200, 40);
  font.draw(img, 10, 30, "Hg \u03bd \u03b2 \u221a", 20, Rgba8{255, 255, 255, 255});
  int lit = 0;
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 200; ++x) lit += img.at(x, y).r > 0;
  EXPECT_GT(lit, 80);
  EXPECT_EQ(img.at(5, 20).r, 0);  // left of the pen start nothing is drawn
}

TEST(Frame, CaptionNamesTheParametersAndLeavesOutBetaWithoutWalls) {
  const std::string with = frame_caption(12.34, "s", 1234.5, 0.9, 0.56, 0.8);
  for (const char* part : {"t = 12.3 s", "1234 collisions per particle", "e_n = 0.9",
                           "\u03bd = 0.56", "\u03b2_w = 0.8"})
    EXPECT_NE(with.find(part), std::string::npos) << part << " in " << with;
  const std::string without = frame_caption(1, "s", 1, 1, 0.7, std::nan(""));
  EXPECT_EQ(without.find("\u03b2_w"), std::string::npos) << without;
}

TEST(Colorbar, TicksAreRoundAndLabelsUseAMinusSign) {
  double step = 0;
  const auto t = nice_ticks(-0.37, 0.37, 5, &step);
  EXPECT_DOUBLE_EQ(step, 0.2);
  ASSERT_EQ(t.size(), 3u);  // -0.2, 0, 0.2
  EXPECT_EQ(tick_label(t[0], step), "\u22120.2");
  EXPECT_EQ(tick_label(t[1], step), "0.0");
  EXPECT_EQ(tick_label(1e-17, step), "0.0");
  EXPECT_EQ(nice_ticks(0, 1, 5, &step).size(), 6u);  // 0, 0.2, ..., 1: both ends round
  EXPECT_EQ(tick_label(40, 20), "40");
}

TEST(Fields, FluctuationsAreAboutTheStripMean) {
  // Two strips: in the lower one c_x = 1 and 3, in the upper one 10 and 14.
  const std::vector<double> x{1, 2, 3, 4}, y{1, 1.5, 8, 9}, vx{1, 3, 10, 14}, vy{0, 2, 0, 0};
  const FrameState s{0, 10, 10, true, x, y, vx, vy};
  std::vector<double> v;
  compute_field(ColorBy::ux, s, 2, v);
  EXPECT_EQ(v, (std::vector<double>{-1, 1, -2, 2}));
  compute_field(ColorBy::uy, s, 2, v);
  EXPECT_EQ(v, (std::vector<double>{-1, 1, 0, 0}));
  compute_field(ColorBy::speed, s, 2, v);
  EXPECT_DOUBLE_EQ(v[0], std::sqrt(2.0));
  compute_field(ColorBy::cx, s, 2, v);
  EXPECT_EQ(v, vx);
}

TEST(Fields, DensityOfALatticeIsItsAreaFractionAlsoAtTheWalls) {
  // Square lattice of spacing 1: number density 1, area fraction pi/4 everywhere, including
  // the rows next to the walls (where the neighbourhood circle is cut by the wall).
  std::vector<double> x, y, vx, vy;
  for (int i = 0; i < 30; ++i)
    for (int j = 0; j < 12; ++j) x.push_back(i + 0.5), y.push_back(j + 0.5);
  vx.assign(x.size(), 0);
  vy.assign(x.size(), 0);
  const FrameState s{0, 30, 12, true, x, y, vx, vy};
  std::vector<double> v;
  compute_field(ColorBy::density, s, 18, v);
  for (std::size_t i = 0; i < v.size(); ++i)
    ASSERT_NEAR(v[i], std::numbers::pi / 4, 0.08) << "disk " << i << " at y = " << y[i];
  // Every other column removed beyond x = 15: that side reads about half as dense (7 instead of
  // 13 lattice points within 2 d, so 0.44 rather than pi/8 = 0.39: a lattice's counting error).
  std::vector<double> x2, y2;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (x[i] < 15 || static_cast<int>(x[i]) % 2 == 0) x2.push_back(x[i]), y2.push_back(y[i]);
  vx.assign(x2.size(), 0);
  vy.assign(x2.size(), 0);
  compute_field(ColorBy::density, FrameState{0, 30, 12, true, x2, y2, vx, vy}, 18, v);
  for (std::size_t i = 0; i < v.size(); ++i)
    if (x2[i] > 18 && x2[i] < 27) {
      ASSERT_NEAR(v[i], std::numbers::pi / 8, 0.075) << "disk at x = " << x2[i];
    }
  std::vector<double> again;
  compute_field(ColorBy::density, FrameState{0, 30, 12, true, x2, y2, vx, vy}, 18, again);
  EXPECT_EQ(v, again);
}
