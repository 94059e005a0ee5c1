#include "render/render_benchmark.hpp"

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "render/frame/colormap.hpp"
#include "render/frame/frame_renderer.hpp"
#include "render/frame/window_stats.hpp"
#include "render/gl/disk_pass.hpp"
#include "render/gl/gl_context.hpp"
#include "render/output/movie_writer.hpp"
#include "render/output/png_writer.hpp"
#include "render/plot/overlay.hpp"

namespace gpf::render {

namespace {

using Clock = std::chrono::steady_clock;

// Wall and CPU time (all threads of the process: llvmpipe's rasteriser threads, x264's) of one
// step. On a machine shared with other work the wall time grows, the CPU time much less.
struct Timing {
  double wall_ms = 0, cpu_ms = 0;
};

double cpu_ms_now() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

class Stopwatch {
 public:
  Stopwatch() : wall_(Clock::now()), cpu_(cpu_ms_now()) {}
  Timing elapsed() const {
    return {std::chrono::duration<double, std::milli>(Clock::now() - wall_).count(),
            cpu_ms_now() - cpu_};
  }

 private:
  Clock::time_point wall_;
  double cpu_;
};

Timing median(std::vector<Timing> v) {
  std::vector<double> w, c;
  for (const Timing& t : v) w.push_back(t.wall_ms), c.push_back(t.cpu_ms);
  std::sort(w.begin(), w.end());
  std::sort(c.begin(), c.end());
  return {w[w.size() / 2], c[c.size() / 2]};
}

// A channel at the paper's area fraction 0.56: N = 900 in W = 31 d (L = 40.7 d); N = 1e5 as wide
// as a 16:9 frame allows (W = 316 d, L = 444 d, about 3.4 px per d at 1080p).
struct Case {
  const char* name;
  int n;
  double length, width;
};
constexpr Case kCases[] = {{"N=900", 900, 40.7, 31.0}, {"N=1e5", 100000, 443.8, 316.0}};

// Disks at random (overlaps do not matter to the renderer) with a parabolic flow and thermal
// noise, so that colours and, from frame to frame, positions vary as in a run.
struct Disks2 {
  std::vector<double> x, y, vx, vy;
  std::vector<Rgba8> colour;
  Disks2(const Case& c, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> ux(0, c.length), uy(0.5, c.width - 0.5);
    std::normal_distribution<double> noise(0, 1);
    for (int i = 0; i < c.n; ++i) {
      x.push_back(ux(rng));
      y.push_back(uy(rng));
      const double s = y.back() / c.width;
      vx.push_back(20 * s * (1 - s) + noise(rng));
      vy.push_back(noise(rng));
      colour.push_back(Colormap::coolwarm().map8(vx.back() - 20 * s * (1 - s), -2, 2));
    }
  }
  void advance(double dt, const Case& c) {
    for (std::size_t i = 0; i < x.size(); ++i) {
      x[i] = std::fmod(x[i] + vx[i] * dt + c.length, c.length);
      y[i] = std::clamp(y[i] + vy[i] * dt, 0.5, c.width - 0.5);
    }
  }
};

void disk_pass_figures(std::FILE* out, const RenderBenchOptions& o) {
  std::fprintf(out, "disk pass (draw + readback, %dx%d, channel filling the frame):\n", o.width,
               o.height);
  for (GlBackend backend : {GlBackend::egl, GlBackend::osmesa}) {
    std::unique_ptr<GlContext> ctx;
    try {
      ctx = GlContext::create(backend, o.width, o.height);
    } catch (const GlError& e) {
      std::fprintf(out, "  %s: unavailable: %s\n", std::string(name_of(backend)).c_str(), e.what());
      continue;
    }
    DiskPass pass(*ctx);
    for (const Case& c : kCases) {
      const Disks2 d(c, 1);
      const Disks disks{d.x, d.y, d.colour};
      const Channel channel{c.length, c.width, true};
      const Camera camera{0, c.length, -0.5, c.width + 0.5};
      Image image;
      std::fprintf(out, "  %-6s %-6s", std::string(name_of(backend)).c_str(), c.name);
      for (DiskPath path : {DiskPath::gl, DiskPath::quads, DiskPath::cpu}) {
        DiskStyle style;
        style.path = path;
        std::vector<Timing> t;
        for (int f = 0; f <= o.frames; ++f) {
          Stopwatch w;
          ctx->clear(Rgba8{255, 255, 255, 255});
          pass.draw(channel, disks, camera, {0, 0, o.width, o.height}, style);
          ctx->read_pixels(image);
          if (f > 0) t.push_back(w.elapsed());  // frame 0 compiles llvmpipe's shader variants
        }
        const Timing m = median(t);
        const char* name = path == DiskPath::gl      ? "points"
                           : path == DiskPath::quads ? "quads"
                                                     : "cpu";
        std::fprintf(out, "  %-6s %6.1f ms [cpu %6.1f]", name, m.wall_ms, m.cpu_ms);
      }
      // The path DiskPath::automatic takes here (the disks' radius in pixels decides).
      const double r_px = 0.5 * std::min(o.width / c.length, o.height / (c.width + 1));
      std::fprintf(out, "  (automatic: %s)\n", use_cpu_path(c.n, r_px) ? "cpu" : "points");
    }
  }
}

// The same frames with scenes/plug-movie.toml's four panels (P(u_x/sigma) and P(u_y/sigma) of
// bins 1 and 9, U_x, T) over a window of 50 frames: what the live overlays cost.
void overlay_figures(std::FILE* out, const RenderBenchOptions& o, const Case& c) {
  std::vector<Panel> panels(4);
  panels[0].kind = PanelKind::pdf_ux, panels[0].bins = {1, 9};
  panels[1].kind = PanelKind::pdf_uy, panels[1].bins = {1, 9};
  panels[2].kind = PanelKind::Ux;
  panels[3].kind = PanelKind::T;
  FrameOptions fo;
  fo.width = o.width;
  fo.height = o.height;
  fo.side_fraction = side_fraction(panels);
  std::unique_ptr<FrameRenderer> renderer;
  std::unique_ptr<OverlayPainter> overlay;
  try {
    renderer = std::make_unique<FrameRenderer>(fo);
    OverlayOptions oo;
    oo.panels = panels;
    oo.length = c.length;
    oo.width = c.width;
    overlay = std::make_unique<OverlayPainter>(std::move(oo));
  } catch (const std::exception& e) {
    std::fprintf(out, "         with panels: unavailable: %s\n", e.what());
    return;
  }
  WindowOptions wo;
  wo.frames = 50;
  wo.pdf_bins = {1, 9};
  WindowStats window(wo);
  Disks2 d(c, 2);
  std::vector<Timing> t;
  for (int f = 0; f <= o.frames; ++f) {
    d.advance(0.05, c);
    const FrameState state{f * 0.05, c.length, c.width, true, d.x, d.y, d.vx, d.vy};
    Stopwatch w;
    window.add(state);
    overlay->set_window(&window);
    renderer->render(state, frame_caption(f * 0.05, "\u221a(d/g)", 12.3 * f, 0.8, 0.56, 0.9), 0,
                     overlay.get());
    if (f > 0) t.push_back(w.elapsed());
  }
  const Timing m = median(t);
  std::fprintf(out, "         with 4 panels %6.1f ms [cpu %6.1f] = %5.1f frames/s\n", m.wall_ms,
               m.cpu_ms, 1e3 / m.wall_ms);
}

void frame_figures(std::FILE* out, const RenderBenchOptions& o) {
  std::fprintf(
      out,
      "whole frame (disks, colour bar, caption; FrameRenderer), PNG (SUB filter, zlib 1, "
      "bands on all cores) and H.264 (RGBA -> yuv420p + libx264, crf %d, 2 threads) separately:\n",
      MovieOptions{}.crf);
  const auto png_path = std::filesystem::temp_directory_path() / "gpf_render_bench.png";
  for (const Case& c : kCases) {
    FrameOptions fo;
    fo.width = o.width;
    fo.height = o.height;
    std::unique_ptr<FrameRenderer> renderer;
    try {
      renderer = std::make_unique<FrameRenderer>(fo);
    } catch (const std::exception& e) {
      std::fprintf(out, "  unavailable: %s\n", e.what());
      return;
    }
    Disks2 d(c, 2);
    std::vector<Timing> render_t, png_t;
    std::vector<Image> frames;
    for (int f = 0; f <= o.frames; ++f) {
      d.advance(0.05, c);
      const FrameState state{f * 0.05, c.length, c.width, true, d.x, d.y, d.vx, d.vy};
      Stopwatch w;
      const Image& image =
          renderer->render(state, frame_caption(f * 0.05, "\u221a(d/g)", 12.3 * f, 0.8, 0.56, 0.9));
      const Timing t = w.elapsed();
      Stopwatch wp;
      write_png(png_path, image);
      if (f == 0) continue;
      render_t.push_back(t);
      png_t.push_back(wp.elapsed());
      frames.push_back(image);
    }
    const Timing r = median(render_t), p = median(png_t);
    std::fprintf(out,
                 "  %-6s frame %6.1f ms [cpu %6.1f] = %5.1f frames/s   PNG %6.1f ms [cpu %6.1f] "
                 "(%.0f kB)\n",
                 c.name, r.wall_ms, r.cpu_ms, 1e3 / r.wall_ms, p.wall_ms, p.cpu_ms,
                 std::filesystem::file_size(png_path) / 1024.0);
    overlay_figures(out, o, c);
    for (const char* preset : {"ultrafast", "superfast", "veryfast"}) {
      MovieOptions mo;
      mo.preset = preset;
      const auto movie_path = std::filesystem::temp_directory_path() / "gpf_render_bench.mp4";
      Stopwatch w;
      {
        MovieWriter movie(movie_path, o.width, o.height, 30, mo);
        // Three passes over the frames: enough for x264's lookahead to reach a steady rate.
        for (int pass = 0; pass < 3; ++pass)
          for (const Image& f : frames) movie.add(f);
        movie.close();
      }
      const Timing t = w.elapsed();
      const double n = 3.0 * frames.size();
      std::fprintf(out, "         H.264 %-9s %5.1f frames/s [cpu %5.1f ms a frame]\n", preset,
                   1e3 * n / t.wall_ms, t.cpu_ms / n);
      std::filesystem::remove(movie_path);
    }
  }
  std::filesystem::remove(png_path);
}

}  // namespace

int run_render_benchmark(const RenderBenchOptions& o, std::FILE* out) {
  std::fprintf(out,
               "gpf render benchmark: %dx%d, median of %d frames; wall ms, and [cpu ms] of all "
               "threads (the wall time grows when other work shares the cores)\n",
               o.width, o.height, o.frames);
  try {
    auto ctx = GlContext::create(GlBackend::automatic, 64, 64);
    std::fprintf(out, "GL: %s\n", ctx->description().c_str());
  } catch (const GlError& e) {
    std::fprintf(out, "no GL context: %s\n", e.what());
    return 1;
  }
  disk_pass_figures(out, o);
  frame_figures(out, o);
  return 0;
}

}  // namespace gpf::render
