// Reference images: small deterministic frames compared with PNGs in tests/render/reference/,
// on every GL backend that is available here. To regenerate them after an intended change of
// the pictures (look at them first):
//   GPF_UPDATE_REFERENCE=1 build/test_render --gtest_filter='*Reference*'
// which rewrites tests/render/reference/*.png from the EGL backend (OSMesa if EGL is missing).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "render/frame/frame_renderer.hpp"
#include "render/output/png_writer.hpp"

using namespace gpf::render;
using gpf::CameraKind;
using gpf::ColorBy;
using gpf::ColormapChoice;
using gpf::GlBackend;
using gpf::name_of;
using gpf::Panel;
using gpf::PanelKind;
using gpf::WallSide;
namespace fs = std::filesystem;

namespace {

const fs::path kReference = fs::path(GPF_SOURCE_DIR) / "tests/render/reference";

// A 30 x 12 channel: a hexagonal patch (a "plug") in the middle, a dilute gas around it, and
// velocities that vary smoothly with position, all from formulas (no random numbers).
struct Scene {
  std::vector<double> x, y, vx, vy;
  Scene() {
    for (int j = 0; j < 10; ++j)
      for (int i = 0; i < 28; ++i) {
        const double yy = 1.0 + j * 1.05, xx = 0.6 + i * 1.05 + (j % 2) * 0.52;
        const bool plug = yy > 3.5 && yy < 8.5;
        if (!plug && (i + 3 * j) % 3 != 0) continue;
        x.push_back(xx);
        y.push_back(yy);
        vx.push_back(0.8 * std::sin(0.37 * i + 0.11 * j) + (plug ? 1.0 : 0.2));
        vy.push_back(0.5 * std::cos(0.23 * i * j));
      }
  }
  FrameState state(double t = 3.0) const { return {t, 30.0, 12.0, true, x, y, vx, vy}; }
};

struct Case {
  std::string name;
  FrameOptions options;
  double offset = 0;
};

std::vector<Case> cases(GlBackend b) {
  FrameOptions base;
  base.width = 160;
  base.height = 90;
  base.backend = b;
  base.bins = 6;
  std::vector<Case> out;
  out.push_back({"channel_ux", base, 0});
  FrameOptions wall = base;
  wall.field = ColorBy::density;
  wall.camera.kind = CameraKind::wall;
  wall.camera.x0 = 4, wall.camera.x1 = 16;
  wall.camera.wall_depth = 4;
  wall.bin_lines = true;
  wall.bin_numbers = true;
  out.push_back({"wall_density_bins", wall, 0});
  FrameOptions window = base;
  window.field = ColorBy::cx;
  window.camera.kind = CameraKind::window;
  window.camera.x0 = 20, window.camera.x1 = 35;  // across x = L: periodic images
  out.push_back({"window_cx_moved", window, 7.5});
  return out;
}

// How far two images are apart: the fraction of pixels whose largest channel difference
// exceeds 24, and the mean absolute difference per channel.
struct Difference {
  double bad_fraction = 0, mean = 0;
};
Difference compare(const Image& a, const Image& b) {
  Difference d;
  std::size_t bad = 0;
  double sum = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      const Rgba8 p = a.at(x, y), q = b.at(x, y);
      const int m = std::max({std::abs(p.r - q.r), std::abs(p.g - q.g), std::abs(p.b - q.b)});
      bad += m > 24;
      sum += std::abs(p.r - q.r) + std::abs(p.g - q.g) + std::abs(p.b - q.b);
    }
  const double n = double(a.width) * a.height;
  d.bad_fraction = bad / n;
  d.mean = sum / (3 * n);
  return d;
}

class Reference : public ::testing::TestWithParam<GlBackend> {};

}  // namespace

TEST_P(Reference, FramesMatchTheirReferenceImages) {
  const GlBackend backend = GetParam();
  const bool update = std::getenv("GPF_UPDATE_REFERENCE") != nullptr;
  const Scene scene;
  for (const Case& c : cases(backend)) {
    std::unique_ptr<FrameRenderer> r;
    try {
      r = std::make_unique<FrameRenderer>(c.options);
    } catch (const GlError& e) {
      GTEST_SKIP() << "no " << (backend == GlBackend::egl ? "EGL" : "OSMesa")
                   << " context here: " << e.what();
    }
    const Image& img = r->render(scene.state(), "t = 3", c.offset);
    const fs::path ref = kReference / (c.name + ".png");
    if (update) {
      // One backend writes; llvmpipe gives both the same pixels (test_render checks that).
      if (backend == GlBackend::egl || !fs::exists(ref)) write_png(ref, img);
      continue;
    }
    ASSERT_TRUE(fs::exists(ref)) << ref << " is missing; see the comment at the top of this file";
    const Image want = read_png(ref);
    ASSERT_EQ(want.width, img.width) << c.name;
    ASSERT_EQ(want.height, img.height) << c.name;
    // The references come from Mesa's llvmpipe, which draws bit-identical frames run after run
    // (so on this machine the difference is 0). Other drivers rasterise the disks' anti-aliased
    // edges (coverage from gl_FragCoord in the fragment shader) with other rules and precision,
    // so edge pixels may differ by a few tens of levels; disk interiors, walls, the colour bar
    // and the text (drawn on the CPU) do not. Edge pixels are under 20 % of these frames: a
    // real change (a moved disk, another colour, a lost label) gives a mean difference well
    // above 2 levels or several % of pixels off by more than 24.
    const Difference d = compare(img, want);
    EXPECT_LE(d.bad_fraction, 0.02) << c.name;
    EXPECT_LE(d.mean, 2.0) << c.name;
    if (d.bad_fraction > 0.02 || d.mean > 2.0)
      write_png(fs::temp_directory_path() / ("gpf-" + c.name + "-got.png"), img);
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, Reference, ::testing::Values(GlBackend::egl, GlBackend::osmesa),
                         [](const auto& info) {
                           return std::string(info.param == GlBackend::egl ? "egl" : "osmesa");
                         });

TEST(ReferenceSelfCheck, TheComparisonCatchesAMovedDisk) {
  // The tolerance must not be so loose that a visible change passes: shift the whole picture
  // by two pixels and it must fail.
  FrameOptions o;
  o.width = 160, o.height = 90;
  std::unique_ptr<FrameRenderer> r;
  try {
    r = std::make_unique<FrameRenderer>(o);
  } catch (const GlError& e) {
    GTEST_SKIP() << e.what();
  }
  const Scene s;
  const Image a = r->render(s.state(), "t = 3");
  Scene moved = s;
  for (double& x : moved.x) x += 0.6;
  const Image b = r->render(moved.state(), "t = 3");
  const Difference d = compare(a, b);
  EXPECT_TRUE(d.bad_fraction > 0.02 || d.mean > 2.0) << d.bad_fraction << " " << d.mean;
}
