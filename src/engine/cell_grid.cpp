#include "engine/cell_grid.hpp"

#include "engine/archive.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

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
  // Groemer's bound on points at mutual distance >= d in a convex region of area A and perimeter
  // P: N <= (2/sqrt 3) A + P/2 + 1. One more slot for a centre a round-off outside the cell.
  const double bound = 2.0 / std::sqrt(3.0) * ex_ * ey_ + (ex_ + ey_) + 1.0;
  capacity_ = std::min(particles, static_cast<int>(bound) + 1);
  // Counts 0, slots -1; padded so that append_members may copy kCopySlots slots from the last cell.
  const std::size_t cells = static_cast<std::size_t>(nx_) * ny_;
  blocks_.assign(cells * (capacity_ + 1) + kCopySlots, -1);
  for (std::size_t c = 0; c < cells; ++c) blocks_[c * (capacity_ + 1)] = 0;
}

int CellGrid::cell_of(double x, double y) const {
  const int cx = std::clamp(static_cast<int>(std::floor(x / ex_)), 0, nx_ - 1);
  const int cy = std::clamp(static_cast<int>(std::floor(y / ey_)), 0, ny_ - 1);
  return index(cx, cy);
}

int CellGrid::insert(int p, int cell) {
  int* b = block(cell);
  int& n = b[0];
  if (n == capacity_) throw std::logic_error("cell over its packing bound: disks overlap");
  b[1 + n] = p;
  return n++;
}

int CellGrid::remove(int cell, int slot) {
  int* b = block(cell);
  int* m = b + 1;
  const int last = --b[0];
  m[slot] = m[last];
  return m[slot];
}

void CellGrid::renumber(const std::vector<int>& new_of) {
  const std::size_t cells = static_cast<std::size_t>(nx_) * ny_;
  for (std::size_t c = 0; c < cells; ++c) {
    int* b = block(static_cast<int>(c));
    for (int s = 0; s < b[0]; ++s) b[1 + s] = new_of[b[1 + s]];
  }
}

void CellGrid::save(ArchiveWriter& out) const {
  out.tag("CELLGRD2");
  out.put(nx_), out.put(ny_), out.put(ex_), out.put(ey_), out.put(periodic_y_), out.put(capacity_);
  out.put(blocks_);
}

void CellGrid::load(ArchiveReader& in) {
  in.expect("CELLGRD2");
  in.get(nx_), in.get(ny_), in.get(ex_), in.get(ey_), in.get(periodic_y_), in.get(capacity_);
  in.get(blocks_);
  const std::size_t cells = static_cast<std::size_t>(nx_) * ny_;
  if (nx_ < 1 || ny_ < 1 || capacity_ < 1 || blocks_.size() != cells * (capacity_ + 1) + kCopySlots)
    throw std::runtime_error("checkpoint: inconsistent cell grid");
}

}  // namespace gpf
