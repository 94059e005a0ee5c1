#include "engine/cell_grid.hpp"

#include <algorithm>
#include <cmath>

namespace gpf {

// Slightly above d, so that a centre a round-off outside its listed cell still finds every
// partner within d among the 3 x 3 neighbouring cells.
static constexpr double kMinEdge = 1.0 + 1e-9;

CellGrid::CellGrid(double length, double width, bool periodic_y, double requested_edge,
                   int particles)
    : periodic_y_(periodic_y) {
  const double edge = std::max(requested_edge, kMinEdge);
  nx_ = std::max(1, static_cast<int>(std::floor(length / edge)));
  ny_ = std::max(1, static_cast<int>(std::floor(width / edge)));
  ex_ = length / nx_;
  ey_ = width / ny_;
  head_.assign(static_cast<size_t>(nx_) * ny_, -1);
  next_.assign(particles, -1);
  prev_.assign(particles, -1);
}

int CellGrid::cell_of(double x, double y) const {
  const int cx = std::clamp(static_cast<int>(std::floor(x / ex_)), 0, nx_ - 1);
  const int cy = std::clamp(static_cast<int>(std::floor(y / ey_)), 0, ny_ - 1);
  return index(cx, cy);
}

void CellGrid::insert(int p, int cell) {
  const int h = head_[cell];
  next_[p] = h;
  prev_[p] = -1;
  if (h >= 0) prev_[h] = p;
  head_[cell] = p;
}

void CellGrid::remove(int p, int cell) {
  const int n = next_[p], pr = prev_[p];
  if (pr >= 0)
    next_[pr] = n;
  else
    head_[cell] = n;
  if (n >= 0) prev_[n] = pr;
}

}  // namespace gpf
