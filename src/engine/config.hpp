#pragma once
// Parameters of one engine run, in engine units (d = m = 1, g as given).
#include <cstdint>

#include "common/hard_disks.hpp"
#include "common/vocabulary.hpp"

namespace gpf {

struct EngineConfig {
  int particles = 900;
  double length = 0;  // L along x (periodic)
  double width = 31;  // W along y
  BoundaryY boundary_y = BoundaryY::walls;
  double gravity = 1;      // g along +x; 0 switches it off
  double e_n = 0.8;        // disk-disk normal restitution
  double e_w = 0.8;        // disk-wall normal restitution
  double beta_w = 0.9;     // disk-wall tangential restitution
  double tc = 1e-5;        // TC model: elastic if a partner collided less than tc ago
  std::uint64_t seed = 1;  // initial placement and velocities
  double temperature = 1;  // initial T0
  // Cell edge in units of d; 0 picks it from the density (cells of about one particle).
  double cell_size = 0;
  // Simulate in a Galilean frame that moves with the mean flow along x (walls slide in it; the
  // wall rule acts on lab-frame velocities). Same physics, far fewer cell crossings when the
  // flow is fast. Everything the engine reports is in the lab frame.
  bool comoving_frame = true;
  // Large systems (N >= 16384) re-sort their storage in cell order now and then, so that
  // neighbours stay close in memory. Invisible in every result; off only to test exactly that.
  bool sort_storage = true;
};

}  // namespace gpf
