// The disk pass's paths: point sprites (one vertex per disk), instanced quads (large disks,
// disks centred outside the framebuffer, and the reference), both with the same fragment shader
// and distances from gl_FragCoord, and the CPU raster (many small disks) with the same coverage
// and blend; on the same disks all must give the same pixels (to one level for the CPU).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "render/gl/disk_pass.hpp"
#include "render/gl/disk_raster.hpp"
#include "render/gl/gl_context.hpp"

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

constexpr int kW = 200, kH = 120;  // 10 px per world unit with the camera below
constexpr Rgba8 kBackground{10, 20, 30, 255};

struct DiskSet {
  std::vector<double> x, y, r;
  std::vector<Rgba8> colour;
  Disks disks() const { return Disks{x, y, colour, 0.5, r}; }
};

std::unique_ptr<GlContext> context_or_skip(std::string& why) {
  try {
    return GlContext::create(GlBackend::automatic, kW, kH);
  } catch (const GlError& e) {
    why = e.what();
    return nullptr;
  }
}

Image draw(GlContext& ctx, DiskPass& pass, const DiskSet& s, const Channel& channel,
           const Camera& camera, DiskPath path, Viewport viewport = {0, 0, kW, kH}) {
  ctx.clear(kBackground);
  DiskStyle style;
  style.path = path;
  pass.draw(channel, s.disks(), camera, viewport, style);
  return ctx.read_pixels();
}

// Largest difference of any channel of any pixel, and how many pixels differ at all.
int max_difference(const Image& a, const Image& b, int& differing) {
  int worst = 0;
  differing = 0;
  for (std::size_t p = 0; p < a.rgba.size(); p += 4) {
    int d = 0;
    for (std::size_t c = 0; c < 4; ++c) d = std::max(d, std::abs(a.rgba[p + c] - b.rgba[p + c]));
    worst = std::max(worst, d);
    differing += d > 0;
  }
  return worst;
}

}  // namespace

TEST(DiskPaths, PointsAndQuadsGiveTheSamePixels) {
  std::string why;
  auto ctx = context_or_skip(why);
  if (!ctx) GTEST_SKIP() << why;
  DiskPass pass(*ctx);
  // Non-overlapping disks (blending order then cannot matter) of radius 0.3 ... 25 px at random
  // sub-pixel positions, opaque and translucent; some straddle x = 0 / L, so that their periodic
  // images (centred outside the framebuffer) take the quad path in the same draw.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(-0.5, 20.5), uy(0.0, 10.0), ur(0.03, 2.5), u8(0, 255);
  DiskSet s;
  for (int tries = 0; tries < 4000 && s.x.size() < 60; ++tries) {
    const double x = ux(rng), y = uy(rng), r = ur(rng) * ur(rng) / 2.5 + 0.03;
    bool free = true;
    for (std::size_t j = 0; j < s.x.size() && free; ++j) {
      // Fringes reach 0.05 world units (half a pixel) beyond each radius; L = 20 periodic.
      const double dx = std::remainder(x - s.x[j], 20.0), dy = y - s.y[j];
      free = std::hypot(dx, dy) > r + s.r[j] + 0.2;
    }
    if (!free) continue;
    s.x.push_back(std::fmod(x + 20.0, 20.0));
    s.y.push_back(y);
    s.r.push_back(r);
    s.colour.push_back(Rgba8{std::uint8_t(u8(rng)), std::uint8_t(u8(rng)), std::uint8_t(u8(rng)),
                             std::uint8_t(s.x.size() % 3 == 0 ? 140 : 255)});
  }
  ASSERT_GE(s.x.size(), 40u);
  const Channel channel{20.0, 10.0, true};
  const Camera camera{0, 20, -1, 11};
  const Image quads = draw(*ctx, pass, s, channel, camera, DiskPath::quads);
  EXPECT_EQ(pass.last_point_count(), 0u);
  const std::size_t instances = pass.last_instance_count();
  const Image mixed = draw(*ctx, pass, s, channel, camera, DiskPath::gl);
  EXPECT_EQ(pass.last_instance_count(), instances);
  // Most go as points, the periodic images centred beyond x = 0 or x = L as quads.
  EXPECT_GT(pass.last_point_count(), instances / 2);
  EXPECT_LT(pass.last_point_count(), instances);
  int differing = 0;
  // Same shader, same inputs: identical pixels are expected. One level of tolerance allows a
  // driver to round a centre computed by the two vertex shaders differently in the last bit;
  // a point square too small to hold the fringe would differ by tens of levels.
  EXPECT_LE(max_difference(quads, mixed, differing), 1);
  std::printf("points vs quads: %d of %d pixels differ\n", differing, kW * kH);
}

TEST(DiskPaths, DiskCentredOutsideTheFramebufferStillShowsItsPart) {
  std::string why;
  auto ctx = context_or_skip(why);
  if (!ctx) GTEST_SKIP() << why;
  DiskPass pass(*ctx);
  const Rgba8 colour{250, 200, 20, 255};
  DiskSet s;
  // The camera starts at x = 2: the disk at x = 1.8 (r = 0.5) is centred 2 px left of the
  // framebuffer, its right part covers pixels 0..2; its image at x = 21.8 is centred inside.
  s.x = {1.8};
  s.y = {5.05};
  s.r = {0.5};
  s.colour = {colour};
  const Image img =
      draw(*ctx, pass, s, Channel{20.0, 10.0, true}, Camera{2, 22, -1, 11}, DiskPath::gl);
  EXPECT_EQ(pass.last_instance_count(), 2u);
  EXPECT_EQ(pass.last_point_count(), 1u);
  EXPECT_EQ(img.at(1, 59), colour);       // 0.35 from the centre: inside
  EXPECT_EQ(img.at(6, 59), kBackground);  // 0.85 from the centre: outside
  EXPECT_EQ(img.at(198, 59), colour);     // the image at 21.8, drawn as a point
}

TEST(DiskPaths, DiskLargerThanTheLargestPointIsAQuad) {
  std::string why;
  auto ctx = context_or_skip(why);
  if (!ctx) GTEST_SKIP() << why;
  DiskPass pass(*ctx);
  const Rgba8 colour{40, 220, 90, 255};
  // Radius just beyond what a point can hold, centred in the frame.
  const double r_px = pass.max_point_px() / 2;
  DiskSet s;
  s.x = {10.05};
  s.y = {5.05};
  s.r = {r_px / 10};
  s.colour = {colour};
  const Image img =
      draw(*ctx, pass, s, Channel{20.0, 10.0, false}, Camera{0, 20, -1, 11}, DiskPath::gl);
  EXPECT_EQ(pass.last_point_count(), 0u);
  EXPECT_GE(pass.last_instance_count(), 1u);
  // llvmpipe's points go to 255 px, so this disk covers the whole 200x120 frame.
  if (r_px > 120) {
    EXPECT_EQ(img.at(0, 0), colour);
  }
  EXPECT_EQ(img.at(100, 59), colour);
}

namespace {

// Random small disks (radius 0.1 ... 6 px) that overlap, some translucent, some straddling x = 0
// / L (periodic images), some reaching over the image border at the top and bottom (the camera
// shows y in [-1, 11], the disks' centres go to -0.3 and 10.3).
DiskSet overlapping_small_disks(unsigned seed, int n) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(0, 20), uy(-0.3, 10.3), ur(0.01, 0.6), u8(0, 255);
  DiskSet s;
  for (int i = 0; i < n; ++i) {
    s.x.push_back(ux(rng));
    s.y.push_back(uy(rng));
    s.r.push_back(ur(rng));
    s.colour.push_back(Rgba8{std::uint8_t(u8(rng)), std::uint8_t(u8(rng)), std::uint8_t(u8(rng)),
                             std::uint8_t(i % 4 == 0 ? 100 : 255)});
  }
  return s;
}

// How many pixels differ by more than one level, and by any amount.
void compare(const Image& a, const Image& b, int& over_one, int& differing) {
  over_one = differing = 0;
  for (std::size_t p = 0; p < a.rgba.size(); p += 4) {
    int d = 0;
    for (std::size_t c = 0; c < 4; ++c) d = std::max(d, std::abs(a.rgba[p + c] - b.rgba[p + c]));
    over_one += d > 1;
    differing += d > 0;
  }
}

}  // namespace

TEST(DiskPaths, CpuAndGlGiveTheSamePixels) {
  std::string why;
  auto ctx = context_or_skip(why);
  if (!ctx) GTEST_SKIP() << why;
  DiskPass pass(*ctx);
  const DiskSet s = overlapping_small_disks(11, 400);
  for (bool walls : {true, false}) {
    const Channel channel{20.0, 10.0, walls};
    const Camera camera{0, 20, -1, 11};
    // The quad path as reference: it draws every disk in order, as the CPU path does (the
    // point path draws its quads after its points, which changes overlaps).
    const Image gl = draw(*ctx, pass, s, channel, camera, DiskPath::quads);
    const std::size_t instances = pass.last_instance_count();
    const Image cpu = draw(*ctx, pass, s, channel, camera, DiskPath::cpu);
    EXPECT_EQ(pass.last_cpu_count(), instances);
    EXPECT_EQ(pass.last_point_count(), 0u);
    int over_one = 0, differing = 0;
    compare(gl, cpu, over_one, differing);
    // Same float formula for the coverage and the same 8-bit blend; what may differ is the
    // last bit of a float (llvmpipe evaluates sqrt and the float -> unorm8 conversion in its
    // own way), which moves an edge pixel's alpha by one level: at most one level, on a few
    // pixels. A wrong radius, centre, half-pixel offset, blend or draw order would differ by
    // tens of levels on many pixels.
    EXPECT_EQ(over_one, 0) << "walls " << walls;
    EXPECT_LT(differing, kW * kH / 100) << "walls " << walls;
    std::printf("cpu vs quads (walls %d): %d of %d pixels differ by one level\n", walls, differing,
                kW * kH);
  }
  // In a viewport off the image's corner (as FrameRenderer's strips and panels are), the CPU
  // path reads and writes back only the viewport: the same pixels as GL's scissored quads,
  // the background outside.
  const Viewport vp{37, 21, 101, 63};
  const Channel channel{20.0, 10.0, true};
  const Image gl = draw(*ctx, pass, s, channel, Camera{0, 20, -1, 11}, DiskPath::quads, vp);
  const Image cpu = draw(*ctx, pass, s, channel, Camera{0, 20, -1, 11}, DiskPath::cpu, vp);
  int over_one = 0, differing = 0;
  compare(gl, cpu, over_one, differing);
  EXPECT_EQ(over_one, 0);
  EXPECT_LT(differing, kW * kH / 100);
  EXPECT_EQ(cpu.at(36, 40), kBackground);
  EXPECT_EQ(cpu.at(60, 20), kBackground);
  EXPECT_EQ(cpu.at(138, 40), kBackground);
  int drawn = 0;
  for (int y = vp.y; y < vp.y + vp.height; ++y)
    for (int x = vp.x; x < vp.x + vp.width; ++x) drawn += !(cpu.at(x, y) == kBackground);
  EXPECT_GT(drawn, vp.width * vp.height / 4);
}

TEST(DiskPaths, CpuPathDrawsPeriodicImagesAndOverTheBackground) {
  std::string why;
  auto ctx = context_or_skip(why);
  if (!ctx) GTEST_SKIP() << why;
  DiskPass pass(*ctx);
  const Rgba8 colour{250, 200, 20, 255};
  DiskSet s;
  s.x = {19.95};  // straddles x = L: its image at -0.05 shows at the left edge
  s.y = {5.05};
  s.r = {0.5};
  s.colour = {colour};
  const Image img =
      draw(*ctx, pass, s, Channel{20.0, 10.0, true}, Camera{0, 20, -1, 11}, DiskPath::cpu);
  EXPECT_EQ(pass.last_cpu_count(), 2u);
  EXPECT_EQ(img.at(1, 59), colour);         // image at -0.05: 0.2 from its centre
  EXPECT_EQ(img.at(198, 59), colour);       // the disk itself
  EXPECT_EQ(img.at(100, 59), kBackground);  // the background read back and kept
}

TEST(DiskPaths, CpuPathDoesNotDependOnThreadsOrVectorisation) {
  // The raster alone, on a large block, so that both bands hold many disks and many cross the
  // band boundary.
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> ux(-5, 405), uy(-5, 305), ur(0.1f, 6), u8(0, 255);
  std::vector<RasterDisk> disks;
  for (int i = 0; i < 20000; ++i)
    disks.push_back(RasterDisk{ux(rng), uy(rng), ur(rng),
                               Rgba8{std::uint8_t(u8(rng)), std::uint8_t(u8(rng)),
                                     std::uint8_t(u8(rng)), std::uint8_t(i % 3 ? 255 : 90)}});
  std::vector<std::uint8_t> one(400 * 300 * 4, 7), two = one;
  raster_disks(disks, PixelBlock{one.data(), 3, 5, 400, 300}, 1);
  raster_disks(disks, PixelBlock{two.data(), 3, 5, 400, 300}, 2);
  EXPECT_TRUE(one == two);
  // The vectorised loop (four pixels at a time) gives the scalar loop's bytes; the odd width
  // puts groups at the right border through the scalar tail.
  std::vector<std::uint8_t> vec(401 * 300 * 4, 7), scalar = vec;
  RasterScratch scratch;
  raster_disks(disks, PixelBlock{vec.data(), 3, 5, 401, 300}, 2, scratch, true);
  raster_disks(disks, PixelBlock{scalar.data(), 3, 5, 401, 300}, 2, scratch, false);
  EXPECT_TRUE(vec == scalar);
  // And it drew something: most pixels are covered by some disk.
  int untouched = 0;
  for (std::size_t p = 0; p < one.size(); p += 4) untouched += one[p + 3] == 7;
  EXPECT_LT(untouched, 400 * 300 / 10);
}

TEST(DiskPaths, AutomaticChoiceTakesTheCpuForManySmallDisks) {
  // N = 1e5 in a 1080p frame: r = 1.7 px (render_benchmark's case); N = 900: r = 17 px.
  EXPECT_TRUE(use_cpu_path(100000, 1.7));
  EXPECT_FALSE(use_cpu_path(900, 17));
  EXPECT_FALSE(use_cpu_path(100000, 40));  // large disks: each pixel is cheaper shaded by GL
  EXPECT_FALSE(use_cpu_path(100, 1.7));    // few disks: the readback and blit do not pay
  std::string why;
  auto ctx = context_or_skip(why);
  if (!ctx) GTEST_SKIP() << why;
  DiskPass pass(*ctx);
  DiskSet many = overlapping_small_disks(5, 3000);
  for (double& r : many.r) r = 0.15;  // 1.5 px
  draw(*ctx, pass, many, Channel{20.0, 10.0, true}, Camera{0, 20, -1, 11}, DiskPath::automatic);
  EXPECT_EQ(pass.last_cpu_count(), pass.last_instance_count());
  many.r[0] = 1.5;  // one disk of 15 px: GL
  draw(*ctx, pass, many, Channel{20.0, 10.0, true}, Camera{0, 20, -1, 11}, DiskPath::automatic);
  EXPECT_EQ(pass.last_cpu_count(), 0u);
  EXPECT_GT(pass.last_point_count(), 0u);
}
