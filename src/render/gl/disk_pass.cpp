#include "render/gl/disk_pass.hpp"

#include <malloc.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <mutex>
#include <stdexcept>
#include <utility>

namespace gpf::render {

Mapping make_mapping(const Camera& c, const Viewport& vp) {
  const double w = c.x1 - c.x0, h = c.y1 - c.y0;
  if (!(w > 0) || !(h > 0) || vp.width <= 0 || vp.height <= 0) {
    throw std::invalid_argument("camera window and viewport must have positive size");
  }
  Mapping m;
  m.scale = std::min(vp.width / w, vp.height / h);
  // Centre the window in the viewport along the axis with spare room.
  const double pad_x = 0.5 * (vp.width - m.scale * w);
  const double pad_y = 0.5 * (vp.height - m.scale * h);
  m.left = vp.x + pad_x - c.x0 * m.scale;
  m.top = vp.y + pad_y + c.y1 * m.scale;
  return m;
}

namespace {
// Per-disk attributes (locations 1-3, shared by both disk programs) from the bound buffer.
void instance_attributes(const GlFunctions& gl, GLsizei stride, GLuint divisor,
                         std::size_t x_offset, std::size_t radius_offset,
                         std::size_t colour_offset) {
  gl.EnableVertexAttribArray(1);
  gl.VertexAttribPointer(1, 2, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<const void*>(x_offset));
  gl.VertexAttribDivisor(1, divisor);
  gl.EnableVertexAttribArray(2);
  gl.VertexAttribPointer(2, 1, GL_FLOAT, GL_FALSE, stride,
                         reinterpret_cast<const void*>(radius_offset));
  gl.VertexAttribDivisor(2, divisor);
  gl.EnableVertexAttribArray(3);
  gl.VertexAttribPointer(3, 4, GL_UNSIGNED_BYTE, GL_TRUE, stride,
                         reinterpret_cast<const void*>(colour_offset));
  gl.VertexAttribDivisor(3, divisor);
}

// llvmpipe bins every frame's primitives into memory it allocates for the frame (tens of MB for
// 1e5 disks) and frees after it; glibc then hands the pages back to the kernel, and in this VM
// each fresh page costs a fault of tens of microseconds: a 1e5-disk frame then costs 240 ms
// instead of 80 ms of CPU (perf stat: ~7000 page faults per frame). Keeping freed memory in the
// process for reuse removes that. Process-wide, set once; gpf is the only user of its heap.
void keep_freed_memory() {
  static std::once_flag once;
  std::call_once(once, [] {
    mallopt(M_MMAP_THRESHOLD, 32 << 20);  // glibc's maximum: blocks up to 32 MB from the heap
    mallopt(M_TRIM_THRESHOLD, 512 << 20);
  });
}
}  // namespace

DiskPass::DiskPass(GlContext& context) : context_(context) {
  keep_freed_memory();
  context_.make_current();
  const ShaderSource frag = load_shader("disk.frag");
  disk_program_ = std::make_unique<ShaderProgram>(context_, load_shader("disk.vert"), frag);
  point_program_ = std::make_unique<ShaderProgram>(context_, load_shader("disk_point.vert"), frag);
  solid_program_ = std::make_unique<ShaderProgram>(context_, load_shader("solid.vert"),
                                                   load_shader("solid.frag"));
  for (auto [program, u] :
       {std::pair{disk_program_.get(), &u_quad_}, std::pair{point_program_.get(), &u_point_}}) {
    u->scale = program->uniform("u_scale");
    u->offset = program->uniform("u_offset");
    u->target = program->uniform("u_target");
  }
  u_solid_target_ = solid_program_->uniform("u_target");
  u_solid_colour_ = solid_program_->uniform("u_colour");

  const GlFunctions& gl = context_.gl();
  // The driver's point size range; GetIntegerv rounds the float limit, so step one pixel back.
  GLint range[2] = {1, 1};
  gl.GetIntegerv(GL_POINT_SIZE_RANGE, range);
  max_point_px_ = std::max(1, range[1] - 1);

  const auto stride = static_cast<GLsizei>(sizeof(Instance));
  static constexpr float kCorners[] = {-1, -1, 1, -1, -1, 1, 1, 1};
  gl.GenVertexArrays(1, &disk_vao_);
  gl.BindVertexArray(disk_vao_);
  gl.GenBuffers(1, &quad_vbo_);
  gl.BindBuffer(GL_ARRAY_BUFFER, quad_vbo_);
  gl.BufferData(GL_ARRAY_BUFFER, sizeof(kCorners), kCorners, GL_STATIC_DRAW);
  gl.EnableVertexAttribArray(0);
  gl.VertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 2 * sizeof(float), nullptr);
  gl.GenBuffers(1, &instance_vbo_);
  gl.BindBuffer(GL_ARRAY_BUFFER, instance_vbo_);
  instance_attributes(gl, stride, 1, offsetof(Instance, x), offsetof(Instance, radius),
                      offsetof(Instance, colour));

  gl.GenVertexArrays(1, &point_vao_);
  gl.BindVertexArray(point_vao_);
  gl.GenBuffers(1, &point_vbo_);
  gl.BindBuffer(GL_ARRAY_BUFFER, point_vbo_);
  instance_attributes(gl, stride, 0, offsetof(Instance, x), offsetof(Instance, radius),
                      offsetof(Instance, colour));

  gl.GenVertexArrays(1, &solid_vao_);
  gl.BindVertexArray(solid_vao_);
  gl.GenBuffers(1, &solid_vbo_);
  gl.BindBuffer(GL_ARRAY_BUFFER, solid_vbo_);
  gl.EnableVertexAttribArray(0);
  gl.VertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 2 * sizeof(float), nullptr);
  gl.BindVertexArray(0);
  context_.check("setting up the disk pass");
}

DiskPass::~DiskPass() {
  try {
    context_.make_current();
    const GlFunctions& gl = context_.gl();
    if (raster_fbo_) gl.DeleteFramebuffers(1, &raster_fbo_);
    if (raster_texture_) gl.DeleteTextures(1, &raster_texture_);
    const unsigned buffers[] = {quad_vbo_, instance_vbo_, point_vbo_, solid_vbo_};
    gl.DeleteBuffers(4, buffers);
    const unsigned arrays[] = {disk_vao_, point_vao_, solid_vao_};
    gl.DeleteVertexArrays(3, arrays);
  } catch (const GlError&) {
    // The context is going away anyway; its objects go with it.
  }
}

namespace {
// Shifts k * period such that [c - r + k p, c + r + k p] overlaps [lo, hi].
void image_range(double c, double r, double period, double lo, double hi, int& k0, int& k1) {
  k0 = static_cast<int>(std::ceil((lo - r - c) / period));
  k1 = static_cast<int>(std::floor((hi + r - c) / period));
}
}  // namespace

void DiskPass::draw(const Channel& channel, const Disks& disks, const Camera& camera,
                    const Viewport& vp, const DiskStyle& style) {
  const std::size_t n = disks.x.size();
  if (disks.y.size() != n || disks.colour.size() != n ||
      (!disks.radii.empty() && disks.radii.size() != n)) {
    throw std::invalid_argument("disk arrays x, y, colour (and radii) must have the same size");
  }
  if (!(channel.length > 0) || !(channel.width > 0)) {
    throw std::invalid_argument("channel length and width must be positive");
  }
  const Mapping m = make_mapping(camera, vp);
  // The world window the whole viewport shows (larger than the camera's along one axis when
  // the aspect ratios differ): images inside it are drawn, all others culled.
  const double wx0 = m.world_x(vp.x), wx1 = m.world_x(vp.x + vp.width);
  const double wy0 = m.world_y(vp.y + vp.height), wy1 = m.world_y(vp.y);

  points_.clear();
  quads_.clear();
  cpu_.clear();
  double max_r = disks.radius;
  if (!disks.radii.empty()) max_r = *std::max_element(disks.radii.begin(), disks.radii.end());
  const bool on_cpu = style.path == DiskPath::cpu ||
                      (style.path == DiskPath::automatic && use_cpu_path(n, max_r * m.scale));
  if (on_cpu)
    cpu_.reserve(n + n / 8);
  else
    points_.reserve(n + n / 8);
  const double L = channel.length, W = channel.width;
  const int H = context_.height();
  const double fb_w = context_.width(), fb_h = H;
  // Framebuffer pixels of the world origin (GL's y upwards), as the vertex shaders compute it.
  const double ox = m.left, oy = H - m.top;
  const bool all_quads = style.path == DiskPath::quads;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = disks.radii.empty() ? disks.radius : disks.radii[i];
    int kx0, kx1, ky0 = 0, ky1 = 0;
    image_range(disks.x[i], r, L, wx0, wx1, kx0, kx1);
    if (!channel.walls) {
      image_range(disks.y[i], r, W, wy0, wy1, ky0, ky1);
    } else if (disks.y[i] + r < wy0 || disks.y[i] - r > wy1) {
      continue;
    }
    const bool point_size_ok = 2 * (r * m.scale + 1) <= max_point_px_;
    for (int ky = ky0; ky <= ky1; ++ky) {
      for (int kx = kx0; kx <= kx1; ++kx) {
        const double x = disks.x[i] + kx * L, y = disks.y[i] + ky * W;
        const Instance inst{static_cast<float>(x), static_cast<float>(y), static_cast<float>(r),
                            disks.colour[i]};
        // GL drops a point whose centre is outside the clip volume (the framebuffer), even if
        // part of its square would show: such disks go as quads. Half a pixel of margin keeps
        // float round-off in the shader from putting a centre just outside.
        const double cx = ox + x * m.scale, cy = oy + y * m.scale;
        if (on_cpu) {
          // Centre and radius in pixels computed in float exactly as the vertex shaders do.
          const float s = static_cast<float>(m.scale);
          cpu_.push_back(RasterDisk{static_cast<float>(ox) + inst.x * s,
                                    static_cast<float>(oy) + inst.y * s, inst.radius * s,
                                    inst.colour});
        } else if (!all_quads && point_size_ok && cx >= 0.5 && cx <= fb_w - 0.5 && cy >= 0.5 &&
                   cy <= fb_h - 0.5)
          points_.push_back(inst);
        else
          quads_.push_back(inst);
      }
    }
  }

  context_.make_current();
  const GlFunctions& gl = context_.gl();
  // GL's framebuffer y runs upwards from the bottom row; the viewport is given top-down.
  gl.Enable(GL_SCISSOR_TEST);
  gl.Scissor(vp.x, H - (vp.y + vp.height), vp.width, vp.height);
  gl.Enable(GL_BLEND);
  gl.BlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
  const auto set_uniforms = [&](const DiskUniforms& u) {
    gl.Uniform1f(u.scale, static_cast<float>(m.scale));
    gl.Uniform2f(u.offset, static_cast<float>(ox), static_cast<float>(oy));
    gl.Uniform2f(u.target, static_cast<float>(fb_w), static_cast<float>(fb_h));
  };
  // Orphan and refill: the driver need not wait for the previous frame's draw.
  const auto upload = [&](unsigned vbo, const std::vector<Instance>& v) {
    gl.BindBuffer(GL_ARRAY_BUFFER, vbo);
    gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(v.size() * sizeof(Instance)), v.data(),
                  GL_STREAM_DRAW);
  };
  if (!points_.empty()) {
    gl.Enable(GL_PROGRAM_POINT_SIZE);
    gl.UseProgram(point_program_->id());
    set_uniforms(u_point_);
    gl.BindVertexArray(point_vao_);
    upload(point_vbo_, points_);
    gl.DrawArrays(GL_POINTS, 0, static_cast<GLsizei>(points_.size()));
    gl.Disable(GL_PROGRAM_POINT_SIZE);
  }
  if (!quads_.empty()) {
    gl.UseProgram(disk_program_->id());
    set_uniforms(u_quad_);
    gl.BindVertexArray(disk_vao_);
    upload(instance_vbo_, quads_);
    gl.DrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, static_cast<GLsizei>(quads_.size()));
  }
  if (!cpu_.empty()) draw_on_cpu(vp, style.cpu_threads);
  if (channel.walls) draw_walls(channel, m, vp, style);
  gl.BindVertexArray(0);
  gl.Disable(GL_SCISSOR_TEST);
  context_.check("drawing disks");
}

void DiskPass::draw_on_cpu(const Viewport& vp, int threads) {
  const GlFunctions& gl = context_.gl();
  const int W = context_.width(), H = context_.height();
  // The viewport in GL's framebuffer coordinates, clipped to the framebuffer.
  const int x0 = std::max(0, vp.x), x1 = std::min(W, vp.x + vp.width);
  const int y0 = std::max(0, H - (vp.y + vp.height)), y1 = std::min(H, H - vp.y);
  const int w = x1 - x0, h = y1 - y0;
  if (w <= 0 || h <= 0) return;
  GLint target = 0;
  gl.GetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &target);
  // Read what is there (the disks blend over it), draw, and put it back: a blit of the same
  // size and format is a plain copy in llvmpipe, far cheaper than shading a textured quad.
  pixels_.resize(static_cast<std::size_t>(w) * h * 4);
  gl.BindFramebuffer(GL_READ_FRAMEBUFFER, static_cast<GLuint>(target));
  gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
  gl.ReadPixels(x0, y0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, pixels_.data());
  raster_disks(cpu_, PixelBlock{pixels_.data(), x0, y0, w, h}, threads, scratch_);

  if (!raster_fbo_) gl.GenFramebuffers(1, &raster_fbo_);
  if (!raster_texture_) gl.GenTextures(1, &raster_texture_);
  gl.BindTexture(GL_TEXTURE_2D, raster_texture_);
  gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
  if (w != raster_w_ || h != raster_h_) {
    gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, w, h, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
    raster_w_ = w;
    raster_h_ = h;
    gl.BindFramebuffer(GL_READ_FRAMEBUFFER, raster_fbo_);
    gl.FramebufferTexture2D(GL_READ_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D,
                            raster_texture_, 0);
  }
  gl.TexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, pixels_.data());
  gl.BindTexture(GL_TEXTURE_2D, 0);
  gl.BindFramebuffer(GL_READ_FRAMEBUFFER, raster_fbo_);
  gl.Disable(GL_SCISSOR_TEST);  // a scissored blit would go through llvmpipe's draw path
  gl.BlitFramebuffer(0, 0, w, h, x0, y0, x1, y1, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  gl.Enable(GL_SCISSOR_TEST);
  gl.BindFramebuffer(GL_READ_FRAMEBUFFER, static_cast<GLuint>(target));
  context_.check("drawing disks on the CPU");
}

void DiskPass::draw_walls(const Channel& channel, const Mapping& m, const Viewport& vp,
                          const DiskStyle& style) {
  if (!(style.wall_px > 0)) return;
  const GlFunctions& gl = context_.gl();
  const float H = static_cast<float>(context_.height());
  const float x0 = static_cast<float>(vp.x), x1 = static_cast<float>(vp.x + vp.width);
  // Bands just outside the channel, so they never cover a disk touching the wall.
  const float low = H - static_cast<float>(m.py(0));
  const float high = H - static_cast<float>(m.py(channel.width));
  const float t = static_cast<float>(style.wall_px);
  const float v[] = {x0, low - t,  x1, low - t,  x0, low,  x0, low,
                     x1, low - t,  x1, low,      x0, high, x1, high,
                     x0, high + t, x0, high + t, x1, high, x1, high + t};
  gl.UseProgram(solid_program_->id());
  gl.Uniform2f(u_solid_target_, static_cast<float>(context_.width()), H);
  const Rgba8 c = style.wall;
  gl.Uniform4f(u_solid_colour_, c.r / 255.0f, c.g / 255.0f, c.b / 255.0f, c.a / 255.0f);
  gl.BindVertexArray(solid_vao_);
  gl.BindBuffer(GL_ARRAY_BUFFER, solid_vbo_);
  gl.BufferData(GL_ARRAY_BUFFER, sizeof(v), v, GL_STREAM_DRAW);
  gl.DrawArrays(GL_TRIANGLES, 0, 12);
}

}  // namespace gpf::render
