#pragma once
// Per-disk scalar fields that colour a frame, computed from positions and velocities alone (a
// snapshot), so the renderer needs nothing from the engine. Everything here is deterministic:
// the same snapshot gives bit-identical values, so resumed runs redraw identical frames.
#include <span>
#include <string_view>
#include <vector>

#include "common/hard_disks.hpp"
#include "common/vocabulary.hpp"

namespace gpf::render {

// Fluctuating velocity components are centred on zero: they get a diverging colour map and a
// range symmetric about 0.
bool field_is_signed(ColorBy f);
// What the colour bar says, e.g. "fluctuating velocity u_x"; unit appended by the caller.
std::string_view field_label(ColorBy f);
bool field_is_velocity(ColorBy f);

// The state to draw: the channel x in [0, length) periodic, y in [0, width] between walls (or
// periodic in y without them).
struct FrameState {
  double time = 0;
  double length = 0, width = 0;
  bool walls = true;
  std::span<const double> x, y, vx, vy;
};

// Radius of the neighbourhood of the local area fraction, in d.
inline constexpr double kDensityRadius = 2.0;

// Values of field f for every disk, into out (resized). ux/uy/speed use the fluctuation about
// the instantaneous mean velocity of the disk's strip (bins strips across the width). density
// is the local area fraction, see docs/scenes.md ([render]).
void compute_field(ColorBy f, const FrameState& state, int bins, std::vector<double>& out);

// The value below which a fraction q (in [0, 1]) of values lie, linearly interpolated between
// order statistics; NaN for no values.
double percentile(std::vector<double> values, double q);

}  // namespace gpf::render
