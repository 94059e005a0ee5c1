// Renderer foundation: GL contexts (OSMesa and EGL, headless), the disk pass, colour maps and
// PNG files. Pixel positions follow from the camera: a 200x120 image showing x in [0, 20] and
// y in [-1, 11] has exactly 10 pixels per world unit, world y = 0 at image row 110.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "render/frame/colormap.hpp"
#include "render/gl/disk_pass.hpp"
#include "render/gl/gl_context.hpp"
#include "render/gl/shader.hpp"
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

namespace {

constexpr int kWidth = 200, kHeight = 120;
constexpr Rgba8 kBackground{10, 20, 30, 255};
constexpr Rgba8 kWall{240, 240, 240, 255};
const Channel kChannel{20.0, 10.0, true};
const Camera kCamera{0, 20, -1, 11};
const Viewport kViewport{0, 0, kWidth, kHeight};

// A context of the given backend, or nullptr with the reason in why.
std::unique_ptr<GlContext> try_context(GlBackend backend, std::string& why) {
  try {
    return GlContext::create(backend, kWidth, kHeight);
  } catch (const GlError& e) {
    why = e.what();
    return nullptr;
  }
}

bool near(Rgba8 a, Rgba8 b, int tol = 1) {
  return std::abs(a.r - b.r) <= tol && std::abs(a.g - b.g) <= tol && std::abs(a.b - b.b) <= tol &&
         std::abs(a.a - b.a) <= tol;
}

std::string str(Rgba8 c) {
  return "(" + std::to_string(c.r) + "," + std::to_string(c.g) + "," + std::to_string(c.b) + "," +
         std::to_string(c.a) + ")";
}

struct Scene {
  std::vector<double> x, y, r;
  std::vector<Rgba8> colour;
  void add(double xi, double yi, double ri, Rgba8 c) {
    x.push_back(xi);
    y.push_back(yi);
    r.push_back(ri);
    colour.push_back(c);
  }
  Disks disks() const { return Disks{x, y, colour, 0.5, r}; }
};

Image render(GlContext& ctx, const Scene& scene, const Channel& channel = kChannel) {
  DiskPass pass(ctx);
  ctx.clear(kBackground);
  pass.draw(channel, scene.disks(), kCamera, kViewport, DiskStyle{kWall, 3});
  return ctx.read_pixels();
}

class RenderBackend : public ::testing::TestWithParam<GlBackend> {
 protected:
  void SetUp() override {
    std::string why;
    ctx_ = try_context(GetParam(), why);
    if (!ctx_) GTEST_SKIP() << "no " << name_of(GetParam()) << " context: " << why;
  }
  std::unique_ptr<GlContext> ctx_;
};

}  // namespace

TEST_P(RenderBackend, ContextIsCoreProfileOfRequestedSize) {
  EXPECT_EQ(ctx_->backend(), GetParam());
  EXPECT_EQ(ctx_->width(), kWidth);
  EXPECT_EQ(ctx_->height(), kHeight);
  GLint major = 0;
  ctx_->make_current();
  ctx_->gl().GetIntegerv(GL_MAJOR_VERSION, &major);
  EXPECT_GE(major, 3) << ctx_->description();
  std::printf("[%s] %s\n", std::string(name_of(GetParam())).c_str(), ctx_->description().c_str());
  ctx_->clear(kBackground);
  const Image img = ctx_->read_pixels();
  ASSERT_EQ(img.width, kWidth);
  ASSERT_EQ(img.height, kHeight);
  EXPECT_EQ(img.at(0, 0), kBackground);
  EXPECT_EQ(img.at(kWidth - 1, kHeight - 1), kBackground);
}

TEST_P(RenderBackend, DiskCentreHasItsColourAndOutsideIsBackground) {
  const Rgba8 colour{200, 30, 90, 255};
  Scene scene;
  scene.add(5.05, 5.05, 2.0, colour);  // centre at pixel (50.5, 59.5), radius 20 px
  const Image img = render(*ctx_, scene);
  EXPECT_TRUE(near(img.at(50, 59), colour)) << str(img.at(50, 59));
  // Pixel centres 22 px from the disk centre, right, left, up and down.
  EXPECT_EQ(img.at(72, 59), kBackground) << str(img.at(72, 59));
  EXPECT_EQ(img.at(28, 59), kBackground) << str(img.at(28, 59));
  EXPECT_EQ(img.at(50, 37), kBackground) << str(img.at(50, 37));
  EXPECT_EQ(img.at(50, 81), kBackground) << str(img.at(50, 81));
  // 1 px inside the edge is still (nearly) fully covered.
  EXPECT_TRUE(near(img.at(69, 59), colour, 2)) << str(img.at(69, 59));
}

TEST_P(RenderBackend, RadiusIsExactInPixels) {
  const Rgba8 colour{250, 250, 250, 255};
  for (double r : {0.5, 1.73, 3.0}) {
    Scene scene;
    scene.add(10.05, 5.05, r, colour);  // centre at pixel (100.5, 59.5)
    const Image img = render(*ctx_, scene);
    // Coverage of a pixel from its red value; summed along a line through the centre it is
    // the disk's chord, the diameter (2 r x 10 px), if the edge sits exactly at the radius.
    auto coverage = [&](int x, int y) {
      return (img.at(x, y).r - kBackground.r) / double(colour.r - kBackground.r);
    };
    double across = 0, down = 0;
    for (int x = 0; x < kWidth; ++x) across += coverage(x, 59);
    for (int y = 10; y < 110; ++y) down += coverage(100, y);  // inside the walls' bands
    EXPECT_NEAR(across, 2 * r * 10, 0.5) << "radius " << r;
    EXPECT_NEAR(down, 2 * r * 10, 0.5) << "radius " << r;
  }
}

TEST_P(RenderBackend, DiskStraddlingLengthAppearsAtZero) {
  const Rgba8 colour{30, 200, 60, 255};
  Scene scene;
  scene.add(19.7, 5.05, 1.0, colour);  // covers x in [18.7, 20.7]: 0.7 past x = L
  const Image img = render(*ctx_, scene);
  EXPECT_TRUE(near(img.at(199, 59), colour)) << str(img.at(199, 59));
  // The image at x - L covers [-1.3, 0.7]: pixels 0..6 along the centre row.
  EXPECT_TRUE(near(img.at(2, 59), colour)) << str(img.at(2, 59));
  EXPECT_EQ(img.at(9, 59), kBackground) << str(img.at(9, 59));
  // A disk well inside the channel has no image near x = 0.
  Scene inner;
  inner.add(18.0, 5.05, 1.0, colour);
  const Image img2 = render(*ctx_, inner);
  EXPECT_EQ(img2.at(2, 59), kBackground);
}

TEST_P(RenderBackend, WallsAreBandsOutsideTheChannelAndOnlyWithWalls) {
  const Image with_walls = render(*ctx_, Scene{});
  // y = 0 is image row 110: the band covers rows 110..112, the channel starts above it.
  EXPECT_EQ(with_walls.at(100, 111), kWall) << str(with_walls.at(100, 111));
  EXPECT_EQ(with_walls.at(100, 108), kBackground);
  EXPECT_EQ(with_walls.at(100, 115), kBackground);
  // y = W is row 10: the band covers rows 7..9.
  EXPECT_EQ(with_walls.at(100, 8), kWall) << str(with_walls.at(100, 8));
  EXPECT_EQ(with_walls.at(100, 12), kBackground);
  const Image periodic = render(*ctx_, Scene{}, Channel{20.0, 10.0, false});
  EXPECT_EQ(periodic.at(100, 111), kBackground);
}

TEST_P(RenderBackend, TranslucentColourBlendsOverBackground) {
  Scene scene;
  scene.add(10.05, 5.05, 2.0, Rgba8{255, 255, 255, 128});
  const Image img = render(*ctx_, scene);
  // 128/255 of white over the background.
  const double a = 128 / 255.0;
  EXPECT_NEAR(img.at(100, 59).r, a * 255 + (1 - a) * kBackground.r, 1.0);
  EXPECT_NEAR(img.at(100, 59).b, a * 255 + (1 - a) * kBackground.b, 1.0);
}

TEST_P(RenderBackend, BrokenShaderNamesFileAndDriverLog) {
  const ShaderSource broken{"broken.frag", "test", "#version 330 core\nvoid main() { nope( }\n"};
  try {
    ShaderProgram program(*ctx_, load_shader("disk.vert"), broken);
    FAIL() << "a broken shader compiled";
  } catch (const GlError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("broken.frag"), std::string::npos) << msg;
    // Our own text says "failed to compile"; "error" can only come from the driver's log.
    EXPECT_NE(msg.find("error"), std::string::npos) << msg;
    std::printf("broken shader message: %s\n", msg.c_str());
  }
}

TEST_P(RenderBackend, ShadersComeFromTheSourceTree) {
  const ShaderSource s = load_shader("disk.frag");
  EXPECT_NE(s.origin.find("shaders/disk.frag"), std::string::npos) << s.origin;
  EXPECT_NE(s.text.find("gl_FragCoord"), std::string::npos);
  EXPECT_THROW(load_shader("no-such.vert"), GlError);
  // The fallback embedded at build time is the very file in the source tree.
  for (const char* name :
       {"disk.vert", "disk_point.vert", "disk.frag", "solid.vert", "solid.frag"}) {
    const char* embedded = embedded_shader(name);
    ASSERT_NE(embedded, nullptr) << name;
    EXPECT_EQ(std::string(embedded), load_shader(name).text) << name;
  }
  EXPECT_EQ(embedded_shader("no-such.vert"), nullptr);
}

INSTANTIATE_TEST_SUITE_P(Backends, RenderBackend,
                         ::testing::Values(GlBackend::osmesa, GlBackend::egl),
                         [](const auto& info) { return std::string(name_of(info.param)); });

TEST(RenderBackends, BothRenderIdenticalImages) {
  std::string why_osmesa, why_egl;
  auto osmesa = try_context(GlBackend::osmesa, why_osmesa);
  auto egl = try_context(GlBackend::egl, why_egl);
  if (!osmesa || !egl) GTEST_SKIP() << "need both backends: " << why_osmesa << " " << why_egl;
  Scene scene;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(-1, 21), uy(0.5, 9.5), ur(0.3, 1.5);
  std::uniform_int_distribution<int> uc(0, 255);
  for (int i = 0; i < 200; ++i) {
    scene.add(ux(rng), uy(rng), ur(rng),
              Rgba8{static_cast<std::uint8_t>(uc(rng)), static_cast<std::uint8_t>(uc(rng)),
                    static_cast<std::uint8_t>(uc(rng)), static_cast<std::uint8_t>(uc(rng))});
  }
  // Interleave the two contexts on one thread: each must stay self-contained.
  DiskPass pass_osmesa(*osmesa), pass_egl(*egl);
  osmesa->clear(kBackground);
  egl->clear(kBackground);
  pass_osmesa.draw(kChannel, scene.disks(), kCamera, kViewport);
  pass_egl.draw(kChannel, scene.disks(), kCamera, kViewport);
  const Image a = osmesa->read_pixels(), b = egl->read_pixels();
  ASSERT_EQ(a.rgba.size(), b.rgba.size());
  std::size_t differ = 0, drawn = 0;
  for (std::size_t i = 0; i < a.rgba.size(); i += 4) {
    differ += a.rgba[i] != b.rgba[i] || a.rgba[i + 1] != b.rgba[i + 1] ||
              a.rgba[i + 2] != b.rgba[i + 2] || a.rgba[i + 3] != b.rgba[i + 3];
    drawn += a.rgba[i] != kBackground.r || a.rgba[i + 1] != kBackground.g;
  }
  EXPECT_EQ(differ, 0u);
  EXPECT_GT(drawn, a.rgba.size() / 4 / 4) << "the scene should cover a good part of the frame";
}

TEST(RenderBackends, AutomaticPrefersEgl) {
  std::string why;
  auto egl = try_context(GlBackend::egl, why);
  if (!egl) GTEST_SKIP() << why;
  egl.reset();
  auto ctx = GlContext::create(GlBackend::automatic, 16, 16);
  EXPECT_EQ(ctx->backend(), GlBackend::egl);
}

TEST(RenderBackends, BadRequestsNameTheBackend) {
  for (GlBackend b : {GlBackend::osmesa, GlBackend::egl}) {
    try {
      GlContext::create(b, 0, 10);
      FAIL();
    } catch (const GlError& e) {
      EXPECT_NE(std::string(e.what()).find(name_of(b)), std::string::npos) << e.what();
    }
  }
}

TEST(Colormap, ViridisEndpointsAndMidpointAreTabulated) {
  const Colormap& v = Colormap::viridis();
  auto expect_rgb = [](Rgb c, double r, double g, double b) {
    EXPECT_NEAR(c.r, r, 1e-9);
    EXPECT_NEAR(c.g, g, 1e-9);
    EXPECT_NEAR(c.b, b, 1e-9);
  };
  expect_rgb(v.at(0), 0.267004, 0.004874, 0.329415);
  expect_rgb(v.at(1), 0.993248, 0.906157, 0.143936);
  expect_rgb(v.at(128 / 255.0), 0.127568, 0.566949, 0.550556);  // matplotlib entry 128
  // t = 0.5 lies between matplotlib's entries 127 (0.128729, 0.563265, 0.551229) and 128.
  const Rgb mid = v.at(0.5);
  EXPECT_NEAR(mid.r, 0.5 * (0.128729 + 0.127568), 1e-3);
  EXPECT_NEAR(mid.g, 0.5 * (0.563265 + 0.566949), 1e-3);
  // Clamped outside [lo, hi], linear inside.
  expect_rgb(v.map(-3, 0, 10), 0.267004, 0.004874, 0.329415);
  expect_rgb(v.map(42, 0, 10), 0.993248, 0.906157, 0.143936);
  expect_rgb(v.map(5 * 128 / 255.0, 0, 5), 0.127568, 0.566949, 0.550556);
  EXPECT_EQ(v.map8(0, 0, 1), (Rgba8{68, 1, 84, 255}));
  EXPECT_EQ(v.map8(1, 0, 1), (Rgba8{253, 231, 37, 255}));
  // Lightness grows monotonically: the green channel rises along the whole map.
  for (int i = 1; i <= 100; ++i) EXPECT_GT(v.at(i / 100.0).g, v.at((i - 1) / 100.0).g);
}

TEST(Colormap, CoolwarmIsBlueGreyRed) {
  const Colormap& c = Colormap::coolwarm();
  EXPECT_TRUE(c.diverging());
  const Rgb lo = c.map(-1, -1, 1), hi = c.map(1, -1, 1), mid = c.map(0, -1, 1);
  EXPECT_NEAR(lo.r, 0.334791, 1e-9);
  EXPECT_NEAR(lo.b, 0.756495, 1e-9);
  EXPECT_NEAR(hi.r, 0.694626, 1e-9);
  EXPECT_NEAR(hi.g, 0.002965, 1e-9);
  // Moreland's 32-point table has no entry at 0.5: halfway between entries 15 and 16.
  EXPECT_NEAR(mid.r, 0.5 * (0.852174 + 0.880463), 1e-9);
  EXPECT_NEAR(mid.g, 0.5 * (0.863036 + 0.857749), 1e-9);
  EXPECT_NEAR(mid.b, 0.5 * (0.884521 + 0.842569), 1e-9);
  // Neutral in the middle, blue below, red above.
  EXPECT_LT(std::max({mid.r, mid.g, mid.b}) - std::min({mid.r, mid.g, mid.b}), 0.03);
  EXPECT_GT(lo.b, lo.r);
  EXPECT_GT(hi.r, hi.b);
  EXPECT_NEAR(c.map(-7, -1, 1).b, lo.b, 1e-12);
}

namespace {
std::filesystem::path temp_dir() {
  auto dir =
      std::filesystem::temp_directory_path() /
      ("gpf_test_render_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
       "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
  std::filesystem::create_directories(dir);
  return dir;
}
Image noise_image(int w, int h, bool opaque) {
  Image img(w, h);
  std::mt19937 rng(3);
  for (auto& b : img.rgba) b = static_cast<std::uint8_t>(rng());
  if (opaque) {
    for (std::size_t i = 3; i < img.rgba.size(); i += 4) img.rgba[i] = 255;
  }
  return img;
}
}  // namespace

TEST(Png, WrittenAndReadBackPixelsMatch) {
  const auto dir = temp_dir();
  for (bool alpha : {false, true}) {
    const Image img = noise_image(37, 23, !alpha);
    const auto path = dir / (alpha ? "rgba.png" : "rgb.png");
    write_png(path, img, PngOptions{alpha, 1, alpha});
    const Image back = read_png(path);
    ASSERT_EQ(back.width, img.width);
    ASSERT_EQ(back.height, img.height);
    EXPECT_TRUE(back.rgba == img.rgba) << (alpha ? "RGBA" : "RGB");
  }
  // Only the two PNGs: no temporary left behind.
  int files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 2);
  std::filesystem::remove_all(dir);
}

// Bands of rows are compressed on several threads; the file must be the same bytes whatever
// their number, and read back exactly, for heights that do and do not fill the last band.
TEST(Png, BytesDoNotDependOnThreadsAndReadBack) {
  const auto dir = temp_dir();
  const auto bytes_of = [](const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::vector<char>(std::istreambuf_iterator<char>(in), {});
  };
  for (const int height : {1, 31, 32, 33, 200}) {
    for (const bool alpha : {false, true}) {
      // Flat runs, a gradient and noise, as in a frame.
      Image img = noise_image(101, height, !alpha);
      for (int y = 0; y < height; ++y)
        for (int x = 0; x < 60; ++x)
          for (int c = 0; c < 3; ++c)
            img.rgba[(std::size_t(y) * 101 + x) * 4 + c] =
                std::uint8_t(x < 30 ? 40 + 50 * c : x * 3 + y + c);
      std::vector<char> first;
      for (const int threads : {1, 2, 3, 8}) {
        const auto path = dir / (std::to_string(threads) + "-threads.png");
        PngOptions o;
        o.alpha = alpha;
        o.threads = threads;
        write_png(path, img, o);
        const std::vector<char> bytes = bytes_of(path);
        if (threads == 1) first = bytes;
        EXPECT_TRUE(bytes == first) << "height " << height << ", " << threads << " threads";
        EXPECT_TRUE(read_png(path).rgba == img.rgba) << "height " << height;
      }
    }
  }
  std::filesystem::remove_all(dir);
}

TEST(Png, RenderedFrameRoundTrips) {
  std::unique_ptr<GlContext> ctx;
  try {
    ctx = GlContext::create(GlBackend::automatic, 1920, 1080);
  } catch (const GlError& e) {
    GTEST_SKIP() << e.what();
  }
  DiskPass pass(*ctx);
  Scene scene;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> ux(0, 100), uy(0.5, 30.5), u(0, 1);
  for (int i = 0; i < 900; ++i) {
    scene.add(ux(rng), uy(rng), 0.5, Colormap::viridis().map8(u(rng), 0, 1));
  }
  ctx->clear(Rgba8{255, 255, 255, 255});
  pass.draw(Channel{100, 31, true}, scene.disks(), Camera{0, 100, -1, 32}, {0, 0, 1920, 1080});
  const Image frame = ctx->read_pixels();
  const auto dir = temp_dir();
  const auto path = dir / "frame.png";
  write_png(path, frame);
  EXPECT_TRUE(read_png(path).rgba == frame.rgba);
  std::filesystem::remove_all(dir);
}

TEST(Png, ErrorsNameTheFile) {
  const std::filesystem::path bad = "/nonexistent-gpf-dir/frame.png";
  try {
    write_png(bad, noise_image(4, 4, true));
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(bad.string()), std::string::npos) << e.what();
  }
  const auto dir = temp_dir();
  const auto not_png = dir / "not.png";
  std::FILE* f = std::fopen(not_png.c_str(), "wb");
  std::fputs("this is not a PNG file at all", f);
  std::fclose(f);
  try {
    read_png(not_png);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(not_png.string()), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}
