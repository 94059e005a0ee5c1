#pragma once
// Event-time predictions: pure functions of the relative motion, kept apart so that their edge
// cases (overlap, grazing, turnaround, extreme speeds) can be tested one by one.
#include <cmath>
#include <limits>

namespace gpf {

inline constexpr double kNever = std::numeric_limits<double>::infinity();

// Time until two disks at separation (dx, dy) with relative velocity (dvx, dvy) touch at distance
// sigma. Gravity acts alike on both, so relative motion is linear. Returns kNever if they never
// meet, 0 if they already overlap while approaching (a round-off overlap collides at once
// instead of passing through).
inline double pair_collision_time(double dx, double dy, double dvx, double dvy,
                                  double sigma2 = 1.0) {
  const double b = dx * dvx + dy * dvy;
  if (b >= 0) return kNever;  // receding or moving tangentially
  const double c = dx * dx + dy * dy - sigma2;
  if (c <= 0) return 0;  // overlapping and approaching
  const double a = dvx * dvx + dvy * dvy;
  const double disc = b * b - a * c;
  if (disc <= 0) return kNever;  // miss (a graze touches for zero time and changes nothing)
  // Cancellation-free smaller root of a t^2 + 2 b t + c = 0 with b < 0.
  return c / (-b + std::sqrt(disc));
}

// Time until a centre at y moving with vy reaches lo (vy < 0) or hi (vy > 0).
// A centre already past its wall while moving outward collides at once.
// Selects, not branches: which wall a disk moves towards is a coin toss.
inline double wall_time(double y, double vy, double lo, double hi) {
  const bool up = vy > 0;
  const double edges[2] = {lo, hi};  // indexed: GCC turns `up ? hi : lo` into a branch
  const double t = (edges[up] - y) / vy;
  const bool past = (up & (y >= hi)) | (!up & (y <= lo));
  const double times[2] = {t, 0.0};
  return vy != 0 ? times[past] : kNever;
}

// max(0, t) that also maps NaN to 0, like std::fmax, but inlined: fmax is a libm call under
// IEEE semantics, and it sat in the hot path of every crossing prediction.
inline double clamp_to_zero(double t) {
  return t > 0 ? t : 0.0;
}

// Which cell edge a particle reaches first, and when.
struct Crossing {
  double time;
  int dir;  // -1: lower edge, +1: upper edge, 0: none
};

// Linear crossing of a cell [lo, hi] by a coordinate at u moving with v.
// Written with selects: the sign of v is random, and the branches on it cost about two
// mispredicts per collision in a dense box.
inline Crossing linear_crossing(double u, double v, double lo, double hi) {
  const double edges[2] = {lo, hi};  // indexed: GCC turns `v > 0 ? hi : lo` into a branch
  const double edge = edges[v > 0];
  const double t = clamp_to_zero((edge - u) / v);  // v = 0: +-inf or NaN, replaced below
  return {v != 0 ? t : kNever, (v > 0) - (v < 0)};
}

// Both linear crossings of a cell, along x and along y, computed side by side in one vector
// (one division instead of two): without gravity this is the whole crossing prediction, made
// after every collision. Lane by lane the operations of linear_crossing, so the same bits.
inline void linear_crossings(double x, double y, double vx, double vy, double xlo, double xhi,
                             double ylo, double yhi, Crossing& cx, Crossing& cy) {
  typedef double Pair __attribute__((vector_size(16)));
  typedef long long Mask __attribute__((vector_size(16)));
  const Pair u = {x, y}, v = {vx, vy}, lo = {xlo, ylo}, hi = {xhi, yhi};
  const Pair zero = {0.0, 0.0}, never = {kNever, kNever};
  const Mask up = v > zero, down = v < zero;
  const Pair edge = up ? hi : lo;
  const Pair t = (edge - u) / v;
  const Pair clamped = t > zero ? t : zero;
  const Pair time = v != zero ? clamped : never;
  const Mask dir = down - up;  // masks are -1 where true: (v > 0) - (v < 0)
  cx = {time[0], static_cast<int>(dir[0])};
  cy = {time[1], static_cast<int>(dir[1])};
}

// Crossing of [lo, hi] by u(t) = u + v t + g t^2 / 2 with g > 0 (gravity towards hi).
// The upper edge is always reached eventually (the later root, so that a particle that has just
// entered through hi and turns back is not sent back at once by round-off). The lower edge is
// reached only if the particle moves down far enough before it turns around.
inline Crossing gravity_crossing(double u, double v, double g, double lo, double hi) {
  if (!(g > 0)) return linear_crossing(u, v, lo, hi);
  double t_hi;
  {
    const double c = u - hi;  // <= 0 inside the cell
    const double disc = v * v - 2 * g * c;
    if (disc < 0) {
      t_hi = 0;  // only possible when round-off put u above hi: leave now
    } else if (v < 0) {
      t_hi = (-v + std::sqrt(disc)) / g;
    } else {
      const double q = v + std::sqrt(disc);
      t_hi = q > 0 ? clamp_to_zero(-2 * c / q) : 0;
    }
  }
  if (v < 0) {
    const double c = u - lo;  // >= 0 inside the cell
    if (c <= 0) return {0, -1};
    const double disc = v * v - 2 * g * c;
    if (disc >= 0) {
      const double t_lo = 2 * c / (-v + std::sqrt(disc));  // earlier root, cancellation-free
      if (t_lo < t_hi) return {t_lo, -1};
    }
  }
  return {t_hi, +1};
}

}  // namespace gpf
