#pragma once
// What part of the channel a frame shows: the whole channel, a window of x, or a close-up of the
// band next to one wall; optionally moving along x with the mean flow (co-moving), so that a plug
// that travels with the flow stands still on screen. Knows only the channel's geometry and, for
// the co-moving offset, the disks' velocities at the frames.
#include <span>
#include <string_view>

#include "common/vocabulary.hpp"

namespace gpf::render {

struct CameraSpec {
  CameraKind kind = CameraKind::channel;
  double x0 = 0, x1 = 0;  // window and wall: the x range shown (at offset 0)
  WallSide wall = WallSide::bottom;
  double wall_depth = 6;  // wall: the band of y shown next to the wall, in d
};

// The world rectangle a frame shows, with room for the wall bands (margin, in d) where a wall is
// in view. offset shifts x (co-moving camera); the rectangle may extend past [0, L): the disk
// pass draws periodic images there.
struct WorldRect {
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
};
WorldRect camera_rect(const CameraSpec& camera, double length, double width, bool walls,
                      double margin, double offset);

// The co-moving offset: X(t) = integral of the mean streamwise velocity V(t) of the chosen disks,
// by the trapezoidal rule between consecutive frames (the renderer sees the flow only there), kept
// in [0, L) since the channel is periodic. Plain values, so a checkpoint stores it verbatim and a
// resumed run continues the same offsets.
struct ComovingOffset {
  double offset = 0;     // X at the last frame, in [0, length)
  double last_time = 0;  // time of the last frame
  double last_mean = 0;  // V at the last frame
  bool started = false;  // false before the first frame (X = 0 there)

  // Advances to a frame at time t where the chosen disks have mean velocity mean; returns X(t).
  double advance(double t, double mean, double length);
};

// The offset of a camera moving at a constant velocity: X(t) = velocity t, kept in [0, length).
// A function of t alone, so that it needs no state across frames or checkpoints.
double constant_velocity_offset(double velocity, double t, double length);

// The mean of vx over the disks whose centre y lies in bins [bin_lo, bin_hi] (1-based, of
// `bins` equal strips across width); 0 if there are none.
double band_mean_velocity(std::span<const double> y, std::span<const double> vx, double width,
                          int bins, int bin_lo, int bin_hi);

}  // namespace gpf::render
