#include "render/disk_pass.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>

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

DiskPass::DiskPass(GlContext& context) : context_(context) {
  context_.make_current();
  disk_program_ =
      std::make_unique<ShaderProgram>(context_, load_shader("disk.vert"), load_shader("disk.frag"));
  solid_program_ = std::make_unique<ShaderProgram>(context_, load_shader("solid.vert"),
                                                   load_shader("solid.frag"));
  u_scale_ = disk_program_->uniform("u_scale");
  u_offset_ = disk_program_->uniform("u_offset");
  u_target_ = disk_program_->uniform("u_target");
  u_solid_target_ = solid_program_->uniform("u_target");
  u_solid_colour_ = solid_program_->uniform("u_colour");

  const GlFunctions& gl = context_.gl();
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
  const auto stride = static_cast<GLsizei>(sizeof(Instance));
  gl.EnableVertexAttribArray(1);
  gl.VertexAttribPointer(1, 2, GL_FLOAT, GL_FALSE, stride,
                         reinterpret_cast<const void*>(offsetof(Instance, x)));
  gl.VertexAttribDivisor(1, 1);
  gl.EnableVertexAttribArray(2);
  gl.VertexAttribPointer(2, 1, GL_FLOAT, GL_FALSE, stride,
                         reinterpret_cast<const void*>(offsetof(Instance, radius)));
  gl.VertexAttribDivisor(2, 1);
  gl.EnableVertexAttribArray(3);
  gl.VertexAttribPointer(3, 4, GL_UNSIGNED_BYTE, GL_TRUE, stride,
                         reinterpret_cast<const void*>(offsetof(Instance, colour)));
  gl.VertexAttribDivisor(3, 1);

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
    const unsigned buffers[] = {quad_vbo_, instance_vbo_, solid_vbo_};
    gl.DeleteBuffers(3, buffers);
    const unsigned arrays[] = {disk_vao_, solid_vao_};
    gl.DeleteVertexArrays(2, arrays);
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

  instances_.clear();
  instances_.reserve(n + n / 8);
  const double L = channel.length, W = channel.width;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = disks.radii.empty() ? disks.radius : disks.radii[i];
    int kx0, kx1, ky0 = 0, ky1 = 0;
    image_range(disks.x[i], r, L, wx0, wx1, kx0, kx1);
    if (!channel.walls) {
      image_range(disks.y[i], r, W, wy0, wy1, ky0, ky1);
    } else if (disks.y[i] + r < wy0 || disks.y[i] - r > wy1) {
      continue;
    }
    for (int ky = ky0; ky <= ky1; ++ky) {
      for (int kx = kx0; kx <= kx1; ++kx) {
        instances_.push_back({static_cast<float>(disks.x[i] + kx * L),
                              static_cast<float>(disks.y[i] + ky * W), static_cast<float>(r),
                              disks.colour[i]});
      }
    }
  }

  context_.make_current();
  const GlFunctions& gl = context_.gl();
  const int H = context_.height();
  // GL's framebuffer y runs upwards from the bottom row; the viewport is given top-down.
  gl.Enable(GL_SCISSOR_TEST);
  gl.Scissor(vp.x, H - (vp.y + vp.height), vp.width, vp.height);
  gl.Enable(GL_BLEND);
  gl.BlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
  if (!instances_.empty()) {
    gl.UseProgram(disk_program_->id());
    gl.Uniform1f(u_scale_, static_cast<float>(m.scale));
    gl.Uniform2f(u_offset_, static_cast<float>(m.left), static_cast<float>(H - m.top));
    gl.Uniform2f(u_target_, static_cast<float>(context_.width()), static_cast<float>(H));
    gl.BindVertexArray(disk_vao_);
    gl.BindBuffer(GL_ARRAY_BUFFER, instance_vbo_);
    // Orphan and refill: the driver need not wait for the previous frame's draw.
    gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(instances_.size() * sizeof(Instance)),
                  instances_.data(), GL_STREAM_DRAW);
    gl.DrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, static_cast<GLsizei>(instances_.size()));
  }
  if (channel.walls) draw_walls(channel, m, vp, style);
  gl.BindVertexArray(0);
  gl.Disable(GL_SCISSOR_TEST);
  context_.check("drawing disks");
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
