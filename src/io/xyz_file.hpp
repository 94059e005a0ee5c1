#pragma once
// Extended XYZ frames (the convention of libAtoms/QUIP that ASE, OVITO and VMD read): a line
// with the number of disks, a comment line of key=value pairs (Lattice, Properties, pbc, time,
// step) and one line per disk. docs/export.md#extended-xyz.
#include <cstdint>
#include <string>
#include <vector>

#include "engine/snapshot.hpp"

namespace gpf {

struct XyzFrame {
  const Snapshot* snapshot = nullptr;  // positions in [0, L) x [0, W), velocities; lab frame
  // Each disk's crossings of the periodic edges (unwrapped position = pos + image * edge), as
  // the column image; both null: no such column.
  const std::vector<std::int32_t>* image_x = nullptr;
  const std::vector<std::int32_t>* image_y = nullptr;
  std::int64_t step = 0;
  bool periodic_y = false;  // false: walls at y = 0 and y = W
  double radius = 0.5;      // d / 2
};

// Appends one frame to out. Numbers are written in the shortest form that reads back to the
// same double, so a reader recovers run.h5's values exactly.
void append_xyz_frame(std::string& out, const XyzFrame& frame);

}  // namespace gpf
