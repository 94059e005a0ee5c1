#include "render/frame/fields.hpp"
#include "common/channel_bins.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace gpf::render {

bool field_is_signed(ColorBy f) {
  return f == ColorBy::ux || f == ColorBy::uy;
}

bool field_is_velocity(ColorBy f) {
  return f != ColorBy::density;
}

std::string_view field_label(ColorBy f) {
  switch (f) {
    case ColorBy::ux:
      return "fluctuating velocity u_x = c_x \u2212 \u27e8c_x\u27e9_bin";
    case ColorBy::uy:
      return "fluctuating velocity u_y = c_y \u2212 \u27e8c_y\u27e9_bin";
    case ColorBy::speed:
      return "fluctuating speed |u|";
    case ColorBy::cx:
      return "velocity c_x (lab frame)";
    case ColorBy::density:
      return "local area fraction \u03bd";
  }
  return "";
}

namespace {

// Area of the part of a circle of radius r beyond a line at distance h from its centre.
double segment(double h, double r) {
  if (h >= r) return 0;
  h = std::max(h, -r);
  return r * r * std::acos(h / r) - h * std::sqrt(r * r - h * h);
}

// For every disk, the indices of the disks (itself included) whose centres lie within radius,
// through a cell grid with cells at least radius wide, so the cost is O(N).
std::vector<std::vector<int>> neighbours(const FrameState& s, double radius) {
  const std::size_t n = s.x.size();
  const double L = s.length, W = s.width;
  const int nx = std::max(1, static_cast<int>(L / radius));
  const int ny = std::max(1, static_cast<int>(W / radius));
  const auto cell_x = [&](double x) {
    return std::clamp(static_cast<int>(std::floor(x / L * nx)), 0, nx - 1);
  };
  const auto cell_y = [&](double y) {
    return std::clamp(static_cast<int>(std::floor(y / W * ny)), 0, ny - 1);
  };
  std::vector<std::vector<int>> cells(static_cast<std::size_t>(nx) * ny);
  for (std::size_t i = 0; i < n; ++i)
    cells[static_cast<std::size_t>(cell_y(s.y[i])) * nx + cell_x(s.x[i])].push_back(int(i));
  std::vector<std::vector<int>> out(n);
  std::vector<int> near;
  const double r2 = radius * radius;
  for (std::size_t i = 0; i < n; ++i) {
    const int cx = cell_x(s.x[i]), cy = cell_y(s.y[i]);
    // The 3x3 block, wrapped periodically, without repeats (a grid 1 or 2 cells wide would visit
    // a cell twice).
    near.clear();
    for (int dy = -1; dy <= 1; ++dy) {
      int yy = cy + dy;
      if (yy < 0 || yy >= ny) {
        if (s.walls) continue;
        yy = (yy + ny) % ny;
      }
      for (int dx = -1; dx <= 1; ++dx) near.push_back(yy * nx + (cx + dx + nx) % nx);
    }
    std::sort(near.begin(), near.end());
    near.erase(std::unique(near.begin(), near.end()), near.end());
    for (int c : near)
      for (int j : cells[static_cast<std::size_t>(c)]) {
        double ddx = s.x[i] - s.x[j], ddy = s.y[i] - s.y[j];
        ddx -= L * std::round(ddx / L);  // minimum image along x
        if (!s.walls) ddy -= W * std::round(ddy / W);
        if (ddx * ddx + ddy * ddy <= r2) out[i].push_back(j);
      }
  }
  return out;
}

}  // namespace

void compute_field(ColorBy f, const FrameState& s, int bins, std::vector<double>& out) {
  const std::size_t n = s.x.size();
  if (s.y.size() != n || s.vx.size() != n || s.vy.size() != n)
    throw std::invalid_argument("x, y, vx and vy must have the same size");
  out.assign(n, 0.0);
  if (n == 0) return;
  if (f == ColorBy::cx) {
    std::copy(s.vx.begin(), s.vx.end(), out.begin());
    return;
  }
  if (f == ColorBy::density) {
    const double R = kDensityRadius;
    const auto nb = neighbours(s, R);
    std::vector<double> raw(n);
    for (std::size_t i = 0; i < n; ++i) {
      // The part of the circle inside the channel: near a wall, counting centres over the whole
      // circle would make every wall layer look dilute.
      double area = std::numbers::pi * R * R;
      if (s.walls) area -= segment(s.y[i], R) + segment(s.width - s.y[i], R);
      area = std::max(area, 1e-9);
      raw[i] = double(nb[i].size()) * (std::numbers::pi / 4) / area;
    }
    for (std::size_t i = 0; i < n; ++i) {
      double sum = 0;
      for (int j : nb[i]) sum += raw[static_cast<std::size_t>(j)];
      out[i] = sum / double(nb[i].size());
    }
    return;
  }
  // Instantaneous strip means, as the paper's bin-local fluctuation.
  bins = std::max(bins, 1);
  std::vector<double> mx(bins, 0.0), my(bins, 0.0);
  std::vector<int> count(bins, 0), bin_of(n);
  for (std::size_t i = 0; i < n; ++i) {
    const int b = bin_index(s.y[i], s.width, bins);
    bin_of[i] = b;
    mx[b] += s.vx[i];
    my[b] += s.vy[i];
    ++count[b];
  }
  for (int b = 0; b < bins; ++b)
    if (count[b] > 0) mx[b] /= count[b], my[b] /= count[b];
  for (std::size_t i = 0; i < n; ++i) {
    const double ux = s.vx[i] - mx[bin_of[i]], uy = s.vy[i] - my[bin_of[i]];
    out[i] = f == ColorBy::ux ? ux : f == ColorBy::uy ? uy : std::hypot(ux, uy);
  }
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const double pos = std::clamp(q, 0.0, 1.0) * double(v.size() - 1);
  const std::size_t k = static_cast<std::size_t>(pos);
  if (k + 1 >= v.size()) return v.back();
  return v[k] + (pos - double(k)) * (v[k + 1] - v[k]);
}

}  // namespace gpf::render
