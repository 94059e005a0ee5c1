#pragma once
// Facts about packings of equal hard disks that the engine, the statistics and the renderer share.

namespace gpf {

// Hexagonal close packing, pi / (2 sqrt 3) = 0.90690 rounded: the largest area fraction.
inline constexpr double kClosePacking = 0.9069;

// Henderson's pair correlation at contact for hard disks at area fraction nu,
// g0 = (1 - 7 nu / 16) / (1 - nu)^2 (docs/model.md#enskog-collision-frequency).
constexpr double henderson_g0(double nu) {
  return (1 - 7 * nu / 16) / ((1 - nu) * (1 - nu));
}

}  // namespace gpf
