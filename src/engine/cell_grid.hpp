#pragma once
// Uniform grid of cells, each at least one diameter wide, each holding the indices of its
// particles in a fixed-capacity slot array (contiguous, so a neighbour scan issues independent
// loads instead of chasing a linked list). Each cell's count sits just before its slots, so that
// a row of three cells is one contiguous run of memory: with a million disks a separate count
// array cost an extra cache miss per row scanned. Periodic along x; along y periodic or walls.
#include <cstddef>
#include <cstring>
#include <vector>

#include "engine/big_vector.hpp"

namespace gpf {

class CellGrid {
 public:
  CellGrid() = default;
  // Cells of edge at least max(requested, d) that tile length x width exactly.
  CellGrid(double length, double width, bool periodic_y, double requested_edge, int particles);

  int nx() const { return nx_; }
  int ny() const { return ny_; }
  double edge_x() const { return ex_; }
  double edge_y() const { return ey_; }
  bool periodic_y() const { return periodic_y_; }

  int cell_of(double x, double y) const;
  int ix(int cell) const { return cell % nx_; }
  int iy(int cell) const { return cell / nx_; }
  int index(int ix, int iy) const { return iy * nx_ + ix; }
  int wrap_x(int ix) const { return ix < 0 ? ix + nx_ : (ix >= nx_ ? ix - nx_ : ix); }
  // Row iy if it exists (wrapped when periodic), or -1 beyond a wall.
  int row(int iy) const {
    if (iy >= 0 && iy < ny_) return iy;
    if (!periodic_y_) return -1;
    return iy < 0 ? iy + ny_ : iy - ny_;
  }

  const int* members(int cell) const { return block(cell) + 1; }
  // A cell's block (count, then slots); blocks follow each other at block_stride() ints.
  const int* block_of(int cell) const { return block(cell); }
  int block_stride() const { return capacity_ + 1; }
  int count(int cell) const { return *block(cell); }
  int capacity() const { return capacity_; }
  std::size_t memory_bytes() const { return blocks_.capacity() * sizeof(int); }
  // Appends the members of a cell to out[k...] and returns the new k. The first kCopySlots slots
  // are copied at once whatever the count (out needs kCopySlots of room beyond k): no loop whose
  // length the branch predictor has to guess, except in the rare fuller cell.
  static constexpr int kCopySlots = 8;
  int append_members(int cell, int* out, int k) const {
    const int* b = block(cell);
    const int n = b[0];
    const int* m = b + 1;
    std::memcpy(out + k, m, kCopySlots * sizeof(int));
    for (int s = kCopySlots; s < n; ++s) out[k + s] = m[s];
    return k + n;
  }
  // The members of the 3 x 3 cells around a cell away from every edge (1 <= ix < nx - 1,
  // 1 <= iy < ny - 1), row by row, into out (room for 9 capacities plus kCopySlots); returns
  // their number. The blocks are three runs of three, and out never aliases them: the copies
  // need no reloads between them.
  // The member at `self_slot` of cell (ix, iy), the scanning particle, is left out (the last
  // member of its cell takes its place in out): its own lane in a scan would be wasted.
  int members_around(int ix, int iy, int self_slot, int* __restrict out) const {
    // Cells that hold at most kCopySlots (all dense systems) need no loop for the rest: without
    // it (GCC makes it a memmove call) nothing is spilled around the copies.
    // The usual capacity of cells of edge d (5, edges up to ~1.18 d) gets its block stride as
    // a constant: the nine block addresses are then offsets from one register, not nine values
    // spilled to the stack.
    if (capacity_ == kDenseCapacity)
      return members_around<false, kDenseCapacity + 1>(ix, iy, self_slot, out);
    return capacity_ <= kCopySlots ? members_around<false, 0>(ix, iy, self_slot, out)
                                   : members_around<true, 0>(ix, iy, self_slot, out);
  }
  // Where a particle sits in its cell's list is the caller's to keep (in the particle's own
  // record, which a scan has at hand: a separate array costs a cache miss per scan with a
  // million disks). insert returns the slot; remove fills the slot with the cell's last member
  // and returns that member, whose slot is now `slot` (the removed particle itself if it was
  // the last: no branch for the caller, whether it was is a coin toss).
  int insert(int particle, int cell);
  int remove(int cell, int slot);
  // Particle p becomes new_of[p]; every cell keeps its members in the same slots.
  void renumber(const std::vector<int>& new_of);

  void save(class ArchiveWriter& out) const;
  void load(class ArchiveReader& in);

 private:
  static constexpr int kDenseCapacity = 5;
  // kStride: the block stride if known at compile time, else 0.
  template <bool kCrowded, int kStride>
  int members_around(int ix, int iy, int self_slot, int* __restrict out) const {
    const int stride = kStride > 0 ? kStride : capacity_ + 1;
    const int* __restrict b = block(index(ix - 1, iy - 1));
    const std::ptrdiff_t row = static_cast<std::ptrdiff_t>(nx_) * stride;
    int n = 0;
#pragma GCC unroll 3
    for (int r = 0; r < 3; ++r, b += row)
#pragma GCC unroll 3
      for (int c = 0; c < 3; ++c) {
        const int* q = b + c * stride;
        int count = q[0];
        std::memcpy(out + n, q + 1, kCopySlots * sizeof(int));
        if constexpr (kCrowded)
          for (int s = kCopySlots; s < count; ++s) out[n + s] = q[1 + s];
        if (r == 1 && c == 1) out[n + self_slot] = out[n + count - 1], --count;
        n += count;
      }
    return n;
  }
  int nx_ = 0, ny_ = 0;
  double ex_ = 0, ey_ = 0;
  bool periodic_y_ = false;
  int capacity_ = 0;
  // Per cell: the count, then capacity_ slots.
  const int* block(int cell) const {
    return &blocks_[static_cast<std::size_t>(cell) * (capacity_ + 1)];
  }
  int* block(int cell) {
    return &blocks_[static_cast<std::size_t>(cell) * (capacity_ + 1)];
  }
  BigVector<int> blocks_;
};

}  // namespace gpf
