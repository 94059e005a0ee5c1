#include "engine/pair_batch.hpp"

#include <algorithm>
#include <cmath>

#include "engine/prediction.hpp"

namespace gpf {
namespace {

// Built for AVX2 and for the baseline (SSE2) and chosen at load time; the build stays portable.
// No FMA in either clone (and -ffp-contract=off in ISO C++ mode), so both give the same bits.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define GPF_MULTIVERSION __attribute__((target_clones("avx2", "default")))
#else
#define GPF_MULTIVERSION
#endif

// Position of the earliest collision strictly before `best` (then lowered to it), or -1.
[[gnu::always_inline]] inline int first_collision_body(
    int n, const double* __restrict x, const double* __restrict y, const double* __restrict vx,
    const double* __restrict vy, const double* __restrict bt, const double* __restrict sx,
    const double* __restrict sy, double ax, double ay, double avx, double avy, double t, double g,
    double* __restrict out, double& best) {
  for (int s = 0; s < n; ++s) {
    const double dt = t - bt[s];
    const double gdt = g * dt;
    const double dx = (ax + sx[s]) - (x[s] + (vx[s] + 0.5 * gdt) * dt);
    const double dy = (ay + sy[s]) - (y[s] + vy[s] * dt);
    const double dvx = avx - (vx[s] + gdt), dvy = avy - vy[s];
    const double b = dx * dvx + dy * dvy;
    const double c = dx * dx + dy * dy - 1.0;
    const double a = dvx * dvx + dvy * dvy;
    const double disc = b * b - a * c;
    // Computed for every lane; where disc < 0 the NaN is discarded by the select below.
    const double root = c / (-b + std::sqrt(disc));
    // Bitwise, not short-circuit, logic: no control flow, so the loop vectorises.
    const bool overlapping = c <= 0;
    const bool hit = (b < 0) & (overlapping | (disc > 0));
    const double when = overlapping ? t : t + root;
    out[s] = hit ? when : kNever;
  }
  // The minimum and its first position (as a one-by-one scan keeps the first of equal times),
  // by selects rather than compare-and-branch, which mispredicted about twice per prediction.
  // Four running minima (n is a multiple of 4) keep the chain of dependent selects short.
  double m[4] = {best, best, best, best};
  for (int s = 0; s < n; s += 4)
    for (int k = 0; k < 4; ++k) m[k] = out[s + k] < m[k] ? out[s + k] : m[k];
  const double earliest = std::min(std::min(m[0], m[1]), std::min(m[2], m[3]));
  if (!(earliest < best)) return -1;
  best = earliest;
  int first = 0;
  for (int s = n - 1; s >= 0; --s) first = out[s] == earliest ? s : first;
  return first;
}

// The usual lane count of a full scan gets its own copy with the count known: the loops unroll,
// with no vector remainder to branch around.
GPF_MULTIVERSION
int first_collision(int n, const double* __restrict x, const double* __restrict y,
                    const double* __restrict vx, const double* __restrict vy,
                    const double* __restrict bt, const double* __restrict sx,
                    const double* __restrict sy, double ax, double ay, double avx, double avy,
                    double t, double g, double* __restrict out, double& best) {
  if (n == PairBatch::kFullScanLanes)
    return first_collision_body(PairBatch::kFullScanLanes, x, y, vx, vy, bt, sx, sy, ax, ay, avx,
                                avy, t, g, out, best);
  return first_collision_body(n, x, y, vx, vy, bt, sx, sy, ax, ay, avx, avy, t, g, out, best);
}

}  // namespace

void PairBatch::reserve(int capacity) {
  id_.resize(capacity);
  for (auto* v : {&x_, &y_, &vx_, &vy_, &t_, &sx_, &sy_, &zero_, &time_}) v->assign(capacity, 0.0);
}

int PairBatch::earliest(int n, bool shifted, double ax, double ay, double avx, double avy, double t,
                        double g, double& best) {
  const double* sx = shifted ? sx_.data() : zero_.data();
  const double* sy = shifted ? sy_.data() : zero_.data();
  return first_collision(n, x_.data(), y_.data(), vx_.data(), vy_.data(), t_.data(), sx, sy, ax, ay,
                         avx, avy, t, g, time_.data(), best);
}

}  // namespace gpf
