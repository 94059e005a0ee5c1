// Renderer speed at 1920x1080 (prints, asserts nothing): ms per frame to draw N disks and read
// the pixels back, and ms to write the frame as PNG, for N = 900 (the paper's channel) and
// N = 1e5, on each GL backend that can make a context.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "render/colormap.hpp"
#include "render/disk_pass.hpp"
#include "render/gl_context.hpp"
#include "render/png_writer.hpp"

using namespace gpf::render;
using Clock = std::chrono::steady_clock;

namespace {

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

struct Case {
  const char* name;
  int n;
  double length, width;
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::max(3, std::atoi(argv[1])) : 10;
  const int W = 1920, H = 1080;
  // N = 900: W = 31 d, nu = 0.56 -> L ~ 40 d. N = 1e5 at the same density: a channel as wide
  // as the frame's aspect allows, L ~ 1.78 W, nu ~ 0.56 -> W ~ 316 d.
  const Case cases[] = {{"N=900", 900, 40.3, 31.0}, {"N=1e5", 100000, 562.0, 316.0}};
  std::printf("render_bench: %dx%d, %d frames per case (median)\n", W, H, frames);
  for (Backend backend : {Backend::osmesa, Backend::egl}) {
    std::unique_ptr<GlContext> ctx;
    try {
      ctx = GlContext::create(backend, W, H);
    } catch (const GlError& e) {
      std::printf("%s: unavailable: %s\n", std::string(backend_name(backend)).c_str(), e.what());
      continue;
    }
    std::printf("%s: %s\n", std::string(backend_name(backend)).c_str(), ctx->description().c_str());
    DiskPass pass(*ctx);
    for (const Case& c : cases) {
      std::mt19937 rng(1);
      std::uniform_real_distribution<double> ux(0, c.length), uy(0.5, c.width - 0.5), u(-2, 2);
      std::vector<double> x(c.n), y(c.n);
      std::vector<Rgba8> colour(c.n);
      for (int i = 0; i < c.n; ++i) {
        x[i] = ux(rng);
        y[i] = uy(rng);
        colour[i] = Colormap::coolwarm().map8(u(rng), -1, 1);
      }
      const Disks disks{x, y, colour};
      const Channel channel{c.length, c.width, true};
      const Camera camera{0, c.length, -0.5, c.width + 0.5};
      Image image;
      std::vector<double> draw_ms, read_ms, png_ms;
      const auto out = std::filesystem::temp_directory_path() / "gpf_render_bench.png";
      const char* env_path = std::getenv("GPF_DISK_PATH");
      DiskStyle style;
      if (env_path && std::string(env_path) == "quads") style.path = DiskPath::quads;
      for (int f = 0; f < frames + 1; ++f) {
        auto t0 = Clock::now();
        ctx->clear(Rgba8{255, 255, 255, 255});
        pass.draw(channel, disks, camera, {0, 0, W, H}, style);
        ctx->make_current();
        ctx->gl().Finish();
        const double d = ms_since(t0);
        t0 = Clock::now();
        ctx->read_pixels(image);
        const double r = ms_since(t0);
        t0 = Clock::now();
        write_png(out, image);
        const double p = ms_since(t0);
        if (f == 0) continue;  // warm-up: first use compiles llvmpipe's shader variants
        draw_ms.push_back(d);
        read_ms.push_back(r);
        png_ms.push_back(p);
      }
      std::printf(
          "  %-6s draw %7.1f ms  readback %5.1f ms  draw+readback %7.1f ms  png %6.1f ms"
          " (%.0f kB)\n",
          c.name, median(draw_ms), median(read_ms), median(draw_ms) + median(read_ms),
          median(png_ms), std::filesystem::file_size(out) / 1024.0);
      std::filesystem::remove(out);
    }
  }
  return 0;
}
