#pragma once
// Draws the disks of a channel (periodic in x, walls or periodic in y) into a rectangle of the
// framebuffer, one anti-aliased point sprite (or, for large disks, an instanced quad) per disk
// and per periodic image in view; many small disks are instead drawn on the CPU (disk_raster)
// into a copy of the rectangle that is put back in one blit. Takes plain arrays, like the engine's
// Snapshot, so it knows nothing of the engine itself.
#include <memory>
#include <span>
#include <vector>

#include "render/frame/image.hpp"
#include "render/gl/disk_raster.hpp"
#include "render/gl/gl_context.hpp"
#include "render/gl/shader.hpp"

namespace gpf::render {

// The channel: x in [0, length) periodic; y in [0, width], walls at y = 0 and y = width or
// periodic in y.
struct Channel {
  double length = 0, width = 0;
  bool walls = true;
};

// The disks: centres (world units), one radius for all unless radii is given, one colour each.
struct Disks {
  std::span<const double> x, y;
  std::span<const Rgba8> colour;
  double radius = 0.5;
  std::span<const double> radii = {};  // per disk; overrides radius when not empty
};

// World window to show: x in [x0, x1], y in [y0, y1].
struct Camera {
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
};

// World -> image pixels for a camera in a viewport: one scale for both axes (the aspect ratio is
// kept), the camera's window centred in the viewport, world y upwards, image y downwards.
// Pixel (i, j) covers [i, i+1) x [j, j+1).
struct Mapping {
  double scale = 1;  // pixels per world unit
  double left = 0;   // image x of world x = 0
  double top = 0;    // image y of world y = 0
  double px(double x) const { return left + x * scale; }
  double py(double y) const { return top - y * scale; }
  double world_x(double px) const { return (px - left) / scale; }
  double world_y(double py) const { return (top - py) / scale; }
};
Mapping make_mapping(const Camera& camera, const Viewport& viewport);

// How disks reach the pixels. All give the same pixels to within rounding (one coverage
// function, distances from pixel centres): points cost one vertex per disk, instanced quads
// four, and on llvmpipe the per-primitive work (~0.5 us) dominates for small disks, which the
// CPU path avoids at the fixed price of reading the viewport back and blitting it in again
// (docs/performance.md#renderer has the numbers).
enum class DiskPath {
  automatic,  // cpu for many small disks (use_cpu_path), else gl
  gl,         // points, except disks too large for a point or centred outside the framebuffer
  quads,      // instanced quads for every disk (the reference the other paths are tested against)
  cpu,        // every disk rasterised on the CPU (disk_raster.hpp)
};

// The automatic choice: the CPU path for at least kCpuMinDisks disks, none of them larger than
// kCpuMaxRadiusPx pixels in radius. Set from the benchmark's two cases on llvmpipe
// (docs/performance.md#renderer: at N = 900, 17 px, both paths cost about the same; at N = 1e5,
// 1.7 px, the CPU is 3x faster) and llvmpipe's ~0.5 us per point, which 2000 points make ~1 ms,
// about the CPU path's extra readback and blit; the boundary itself is not tuned further.
constexpr std::size_t kCpuMinDisks = 2000;
constexpr double kCpuMaxRadiusPx = 8;
inline bool use_cpu_path(std::size_t disks, double max_radius_px) {
  return disks >= kCpuMinDisks && max_radius_px <= kCpuMaxRadiusPx;
}

struct DiskStyle {
  Rgba8 wall{60, 60, 60, 255};
  double wall_px = 3;  // band drawn just outside y = 0 and y = width; 0 draws none
  DiskPath path = DiskPath::automatic;
  int cpu_threads = 2;  // threads of the CPU path; the pixels do not depend on it
};

class DiskPass {
 public:
  // Builds the programs and buffers in context (which must outlive the pass). Throws GlError.
  explicit DiskPass(GlContext& context);
  ~DiskPass();
  DiskPass(const DiskPass&) = delete;
  DiskPass& operator=(const DiskPass&) = delete;

  // Draws disks (and walls) clipped to viewport, blending over what is there. Every disk is
  // drawn at each periodic image x + k length (and y + k width without walls) that overlaps the
  // visible window, so a disk straddling x = 0 or x = length shows on both sides. Throws
  // std::invalid_argument if the arrays differ in size, GlError on a GL failure.
  void draw(const Channel& channel, const Disks& disks, const Camera& camera,
            const Viewport& viewport, const DiskStyle& style = {});

  // Instances drawn by the last draw (disks plus periodic images in view), and how many of
  // them went as points.
  std::size_t last_instance_count() const { return points_.size() + quads_.size() + cpu_.size(); }
  std::size_t last_point_count() const { return points_.size(); }
  std::size_t last_cpu_count() const { return cpu_.size(); }
  // The largest point the driver draws, pixels (llvmpipe: 255); larger disks are quads.
  double max_point_px() const { return max_point_px_; }

 private:
  // 16 bytes per disk: world centre and radius as float (exact to ~1e-5 px in a 1080p frame),
  // colour packed as RGBA8.
  struct Instance {
    float x, y, radius;
    Rgba8 colour;
  };
  void draw_on_cpu(const Viewport& vp, int threads);
  void draw_walls(const Channel& channel, const Mapping& m, const Viewport& vp,
                  const DiskStyle& style);

  GlContext& context_;
  std::unique_ptr<ShaderProgram> disk_program_, solid_program_;
  std::unique_ptr<ShaderProgram> point_program_;
  struct DiskUniforms {
    int scale = -1, offset = -1, target = -1;
  } u_quad_, u_point_;
  int u_solid_target_ = -1, u_solid_colour_ = -1;
  unsigned disk_vao_ = 0, quad_vbo_ = 0, instance_vbo_ = 0;
  unsigned point_vao_ = 0, point_vbo_ = 0;
  unsigned solid_vao_ = 0, solid_vbo_ = 0;
  unsigned raster_fbo_ = 0, raster_texture_ = 0;
  int raster_w_ = 0, raster_h_ = 0;  // size of raster_texture_
  double max_point_px_ = 1;
  std::vector<Instance> points_, quads_;
  std::vector<RasterDisk> cpu_;
  std::vector<std::uint8_t> pixels_;  // the viewport's pixels for the CPU path
  RasterScratch scratch_;
};

}  // namespace gpf::render
