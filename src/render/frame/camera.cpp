#include "render/frame/camera.hpp"
#include "common/channel_bins.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace gpf::render {

WorldRect camera_rect(const CameraSpec& c, double L, double W, bool walls, double margin,
                      double offset) {
  const double m = walls ? margin : 0;
  WorldRect r{0, L, -m, W + m};
  if (c.kind != CameraKind::channel) r.x0 = c.x0, r.x1 = c.x1;
  if (c.kind == CameraKind::wall) {
    const double depth = std::clamp(c.wall_depth, 1e-6, W);
    if (c.wall == WallSide::bottom)
      r.y0 = -m, r.y1 = depth;
    else
      r.y0 = W - depth, r.y1 = W + m;
  }
  r.x0 += offset;
  r.x1 += offset;
  return r;
}

double ComovingOffset::advance(double t, double mean, double length) {
  if (started) {
    offset += 0.5 * (last_mean + mean) * (t - last_time);
    offset -= length * std::floor(offset / length);
    if (!(offset < length)) offset = 0;  // floor's round-off can leave exactly length
  }
  started = true;
  last_time = t;
  last_mean = mean;
  return offset;
}

double constant_velocity_offset(double velocity, double t, double length) {
  double x = std::fmod(velocity * t, length);
  if (x < 0) x += length;
  return x < length ? x : 0.0;  // -tiny + length can round to length itself
}

double band_mean_velocity(std::span<const double> y, std::span<const double> vx, double width,
                          int bins, int bin_lo, int bin_hi) {
  double sum = 0;
  long count = 0;
  for (std::size_t i = 0; i < y.size(); ++i) {
    const int b = bin_index(y[i], width, bins) + 1;
    if (b < bin_lo || b > bin_hi) continue;
    sum += vx[i];
    ++count;
  }
  return count > 0 ? sum / double(count) : 0.0;
}

}  // namespace gpf::render
