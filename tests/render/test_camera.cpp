// Cameras: a disk at a known position lands on the expected pixel of the whole-channel, window,
// wall close-up and co-moving views; the co-moving offset integrates the mean velocity.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "render/frame/camera.hpp"
#include "render/frame/frame_renderer.hpp"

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

// One disk (colour by c_x on a fixed range, so it is the map's top colour) in a 40 x 10
// channel with walls.
struct OneDisk {
  std::vector<double> x, y, vx, vy;
  OneDisk(double px, double py) : x{px}, y{py}, vx{1.0}, vy{0.0} {}
  FrameState state(double t = 0) const { return {t, 40.0, 10.0, true, x, y, vx, vy}; }
};

std::unique_ptr<FrameRenderer> make(const CameraSpec& camera, std::string& why) {
  FrameOptions o;
  o.width = 640;
  o.height = 360;
  o.field = ColorBy::cx;
  o.range_auto = false;
  o.range_lo = 0;
  o.range_hi = 1;
  o.camera = camera;
  try {
    return std::make_unique<FrameRenderer>(o);
  } catch (const GlError& e) {
    why = e.what();
    return nullptr;
  }
}

bool is_disk(const Image& img, double px, double py, const Colormap& map) {
  const Rgba8 want = map.map8(1.0, 0, 1);
  const Rgba8 got = img.at(static_cast<int>(px), static_cast<int>(py));
  // The centre of a disk many pixels wide is fully covered: its colour exactly, within the
  // 8-bit rounding of the shader's colour attribute.
  return std::abs(got.r - want.r) <= 2 && std::abs(got.g - want.g) <= 2 &&
         std::abs(got.b - want.b) <= 2;
}

}  // namespace

TEST(Camera, WindowShowsItsXRangeCentredInTheStrip) {
  std::string why;
  CameraSpec c;
  c.kind = CameraKind::window;
  c.x0 = 10, c.x1 = 20;
  auto r = make(c, why);
  if (!r) GTEST_SKIP() << why;
  const OneDisk d(15, 5);  // the centre of the window
  const Image& img = r->render(d.state(), "");
  const FrameLayout& l = r->layout();
  ASSERT_EQ(l.strips.size(), 1u);
  const Viewport& s = l.strips[0];
  // Independent of the mapping: x = 15 is the strip's middle column; y = 5 the middle of
  // [-0.3, 10.3] (the wall margins), i.e. the strip's middle row.
  EXPECT_NEAR(l.strip_mappings[0].px(15), s.x + s.width / 2.0, 1.0);
  EXPECT_NEAR(l.strip_mappings[0].py(5), s.y + s.height / 2.0, 1.0);
  EXPECT_TRUE(is_disk(img, s.x + s.width / 2.0, s.y + s.height / 2.0, r->colormap()));
  // The window is 10 d wide: a disk is a tenth of the strip, about.
  EXPECT_NEAR(l.strip_mappings[0].scale * 10, s.width, 2.0);
}

TEST(Camera, WallCloseUpShowsTheBandNextToTheWall) {
  std::string why;
  CameraSpec c;
  c.kind = CameraKind::wall;
  c.x0 = 0, c.x1 = 12;
  c.wall = WallSide::bottom;
  c.wall_depth = 3;
  auto r = make(c, why);
  if (!r) GTEST_SKIP() << why;
  const OneDisk d(6, 1.2);
  const Image& img = r->render(d.state(), "");
  const FrameLayout& l = r->layout();
  ASSERT_EQ(l.strips.size(), 1u);
  const Viewport& s = l.strips[0];
  EXPECT_DOUBLE_EQ(l.view.y0, -0.3);  // the wall band's margin below y = 0
  EXPECT_DOUBLE_EQ(l.view.y1, 3.0);
  // y = 1.2 is (1.2 + 0.3) / 3.3 of the way up from the strip's bottom edge.
  const double py = s.y + s.height - (1.5 / 3.3) * s.height;
  EXPECT_NEAR(l.strip_mappings[0].py(1.2), py, 1.0);
  EXPECT_TRUE(is_disk(img, s.x + s.width / 2.0, py, r->colormap()));
  // The close-up magnifies: 12 d across the strip, larger than the whole channel would show.
  EXPECT_GT(l.strip_mappings[0].scale, 640.0 / 40.0);
  // The top wall is out of view: nothing of the channel above y = 3 is drawn.
  c.wall = WallSide::top;
  auto top = make(c, why);
  ASSERT_TRUE(top);
  const OneDisk up(6, 8.8);
  const Image& img2 = top->render(up.state(), "");
  const FrameLayout& l2 = top->layout();
  EXPECT_DOUBLE_EQ(l2.view.y0, 7.0);
  EXPECT_DOUBLE_EQ(l2.view.y1, 10.3);
  EXPECT_TRUE(
      is_disk(img2, l2.strip_mappings[0].px(6), l2.strip_mappings[0].py(8.8), top->colormap()));
}

TEST(Camera, CoMovingOffsetKeepsADiskMovingWithTheFlowInPlace) {
  std::string why;
  CameraSpec c;
  c.kind = CameraKind::window;
  c.x0 = 0, c.x1 = 10;
  auto r = make(c, why);
  if (!r) GTEST_SKIP() << why;
  ComovingOffset off;
  // The disk moves at v = 3: from x = 5 at t = 0 it wraps round the 40 d channel.
  const double v = 3;
  double px0 = -1, py0 = -1;
  for (int k = 0; k < 6; ++k) {
    const double t = 4.0 * k;  // 12 d per frame, past x = L = 40 at the fourth
    OneDisk d(std::fmod(5 + v * t, 40.0), 5);
    d.vx = {v};
    const double x = off.advance(t, band_mean_velocity(d.y, d.vx, 10, 5, 1, 5), 40.0);
    EXPECT_NEAR(x, std::fmod(v * t, 40.0), 1e-9) << k;
    const Image& img = r->render(d.state(t), "", x);
    const Mapping& m = r->layout().strip_mappings[0];
    // The pixel of the disk's centre, through its periodic image inside the view.
    double image_x = d.x[0];
    while (image_x < r->layout().view.x0) image_x += 40;
    while (image_x >= r->layout().view.x1) image_x -= 40;
    const double px = m.px(image_x), py = m.py(5);
    if (k == 0) px0 = px, py0 = py;
    EXPECT_NEAR(px, px0, 1e-6) << k;
    EXPECT_NEAR(py, py0, 1e-6) << k;
    EXPECT_TRUE(is_disk(img, px0, py0, r->colormap())) << k;
  }
}

TEST(Camera, CoMovingOffsetIsTheTrapezoidalIntegralOfTheMeanVelocity) {
  ComovingOffset off;
  EXPECT_EQ(off.advance(2.0, 1.0, 10), 0.0);          // the first frame is the origin
  EXPECT_DOUBLE_EQ(off.advance(4.0, 3.0, 10), 4.0);   // (1 + 3) / 2 * 2
  EXPECT_DOUBLE_EQ(off.advance(5.0, -1.0, 10), 5.0);  // + (3 - 1) / 2 * 1
  EXPECT_DOUBLE_EQ(off.advance(7.0, -5.0, 10), 9.0);  // - 6, wrapped into [0, 10)
}

TEST(Camera, AConstantVelocityCameraIsAtVTimesTModL) {
  // V t mod L, in [0, L), for either sign and for times many channel lengths on; fmod is exact,
  // so the only round-off is that of the product V t (relative 1e-16 of it).
  for (double V : {2.5, -2.5, 106.98736143629395, 0.0})
    for (double t : {0.0, 0.3, 3.9, 17.0, 1234.5678})
      for (double L : {10.0, 760.02}) {
        const double x = constant_velocity_offset(V, t, L);
        EXPECT_GE(x, 0.0);
        EXPECT_LT(x, L);
        const double want = V * t - L * std::floor(V * t / L);
        EXPECT_NEAR(x, want < L ? want : 0.0, 1e-12 * std::max(1.0, std::fabs(V * t)))
            << V << " " << t << " " << L;
      }
  EXPECT_DOUBLE_EQ(constant_velocity_offset(2.5, 3.9, 10), 9.75);
  EXPECT_DOUBLE_EQ(constant_velocity_offset(2.5, 4.0, 10), 0.0);
  EXPECT_DOUBLE_EQ(constant_velocity_offset(-2.5, 1.0, 10), 7.5);
}

TEST(Camera, BandMeanVelocityUsesOnlyTheChosenBins) {
  const std::vector<double> y = {0.5, 1.5, 2.5, 3.5}, vx = {1, 2, 3, 10};
  EXPECT_DOUBLE_EQ(band_mean_velocity(y, vx, 4, 4, 1, 4), 4.0);
  EXPECT_DOUBLE_EQ(band_mean_velocity(y, vx, 4, 4, 2, 3), 2.5);
  EXPECT_DOUBLE_EQ(band_mean_velocity(y, vx, 4, 4, 4, 4), 10.0);
}
