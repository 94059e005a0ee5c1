#include "engine/pair_batch.hpp"

#include <algorithm>
#include <cmath>

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#include <immintrin.h>
#define GPF_RECORDS_AVX2 1
#endif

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

#ifdef GPF_RECORDS_AVX2
// first_collision_body over records, four lanes per step, with the image shifts sx, sy when
// kShifted. Every operation is the scalar one in the same order (no FMA: the target is avx2
// alone), so each lane's time is the same double.
template <bool kShifted>
__attribute__((target("avx2"))) int first_collision_in_records(
    int n, const int* ids, const double* records, const double* sx, const double* sy, double ax,
    double ay, double avx, double avy, double t, double g, double& best) {
  // Unshifted, ax + 0.0 stands for ax + sx[s] with sx = 0: the same bits as earliest().
  const __m256d AX0 = _mm256_set1_pd(kShifted ? ax : ax + 0.0);
  const __m256d AY0 = _mm256_set1_pd(kShifted ? ay : ay + 0.0);
  const __m256d AVX = _mm256_set1_pd(avx), AVY = _mm256_set1_pd(avy);
  const __m256d T = _mm256_set1_pd(t), G = _mm256_set1_pd(g), HALF = _mm256_set1_pd(0.5);
  const __m256d ONE = _mm256_set1_pd(1.0), ZERO = _mm256_setzero_pd(), INF = _mm256_set1_pd(kNever);
  const __m256d SIGN = _mm256_set1_pd(-0.0), FOUR = _mm256_set1_pd(4.0);
  __m256d earliest = _mm256_set1_pd(best), where = _mm256_set1_pd(-1.0);
  __m256d lane = _mm256_set_pd(3.0, 2.0, 1.0, 0.0);
  constexpr int R = PairBatch::kRecordDoubles;
  for (int s = 0; s < n; s += 4) {
    const double* p0 = records + static_cast<std::ptrdiff_t>(ids[s]) * R;
    const double* p1 = records + static_cast<std::ptrdiff_t>(ids[s + 1]) * R;
    const double* p2 = records + static_cast<std::ptrdiff_t>(ids[s + 2]) * R;
    const double* p3 = records + static_cast<std::ptrdiff_t>(ids[s + 3]) * R;
    const __m256d r0 = _mm256_load_pd(p0), r1 = _mm256_load_pd(p1);
    const __m256d r2 = _mm256_load_pd(p2), r3 = _mm256_load_pd(p3);
    const __m256d lo01 = _mm256_unpacklo_pd(r0, r1), hi01 = _mm256_unpackhi_pd(r0, r1);
    const __m256d lo23 = _mm256_unpacklo_pd(r2, r3), hi23 = _mm256_unpackhi_pd(r2, r3);
    const __m256d x = _mm256_permute2f128_pd(lo01, lo23, 0x20);
    const __m256d vx = _mm256_permute2f128_pd(lo01, lo23, 0x31);
    const __m256d y = _mm256_permute2f128_pd(hi01, hi23, 0x20);
    const __m256d vy = _mm256_permute2f128_pd(hi01, hi23, 0x31);
    const __m256d bt = _mm256_set_pd(p3[4], p2[4], p1[4], p0[4]);
    const __m256d AX = kShifted ? _mm256_add_pd(AX0, _mm256_loadu_pd(sx + s)) : AX0;
    const __m256d AY = kShifted ? _mm256_add_pd(AY0, _mm256_loadu_pd(sy + s)) : AY0;
    const __m256d dt = _mm256_sub_pd(T, bt);
    const __m256d gdt = _mm256_mul_pd(G, dt);
    const __m256d dx = _mm256_sub_pd(
        AX, _mm256_add_pd(x, _mm256_mul_pd(_mm256_add_pd(vx, _mm256_mul_pd(HALF, gdt)), dt)));
    const __m256d dy = _mm256_sub_pd(AY, _mm256_add_pd(y, _mm256_mul_pd(vy, dt)));
    const __m256d dvx = _mm256_sub_pd(AVX, _mm256_add_pd(vx, gdt));
    const __m256d dvy = _mm256_sub_pd(AVY, vy);
    const __m256d b = _mm256_add_pd(_mm256_mul_pd(dx, dvx), _mm256_mul_pd(dy, dvy));
    const __m256d c =
        _mm256_sub_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), ONE);
    const __m256d a = _mm256_add_pd(_mm256_mul_pd(dvx, dvx), _mm256_mul_pd(dvy, dvy));
    const __m256d disc = _mm256_sub_pd(_mm256_mul_pd(b, b), _mm256_mul_pd(a, c));
    const __m256d root =
        _mm256_div_pd(c, _mm256_add_pd(_mm256_xor_pd(b, SIGN), _mm256_sqrt_pd(disc)));
    const __m256d overlapping = _mm256_cmp_pd(c, ZERO, _CMP_LE_OQ);
    const __m256d hit =
        _mm256_and_pd(_mm256_cmp_pd(b, ZERO, _CMP_LT_OQ),
                      _mm256_or_pd(overlapping, _mm256_cmp_pd(disc, ZERO, _CMP_GT_OQ)));
    const __m256d when = _mm256_blendv_pd(_mm256_add_pd(T, root), T, overlapping);
    const __m256d time = _mm256_blendv_pd(INF, when, hit);
    // Strictly earlier only: each lane keeps the first of equal times, as a one-by-one scan.
    const __m256d sooner = _mm256_cmp_pd(time, earliest, _CMP_LT_OQ);
    earliest = _mm256_blendv_pd(earliest, time, sooner);
    where = _mm256_blendv_pd(where, lane, sooner);
    lane = _mm256_add_pd(lane, FOUR);
  }
  // The earliest of the four lanes, then the first position holding it.
  __m256d m = _mm256_min_pd(earliest, _mm256_permute2f128_pd(earliest, earliest, 0x01));
  m = _mm256_min_pd(m, _mm256_permute_pd(m, 0x5));
  const double first_time = _mm256_cvtsd_f64(m);
  if (!(first_time < best)) return -1;
  best = first_time;
  __m256d w = _mm256_blendv_pd(INF, where, _mm256_cmp_pd(earliest, m, _CMP_EQ_OQ));
  w = _mm256_min_pd(w, _mm256_permute2f128_pd(w, w, 0x01));
  w = _mm256_min_pd(w, _mm256_permute_pd(w, 0x5));
  return static_cast<int>(_mm256_cvtsd_f64(w));
}
#endif

}  // namespace

#ifdef GPF_RECORDS_AVX2
// Decided once at start-up (cpu_init first: static initialisers may run before libgcc's).
static bool use_avx2 = [] {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") != 0;
}();
#endif

void PairBatch::use_portable_path(bool portable) {
#ifdef GPF_RECORDS_AVX2
  use_avx2 = !portable && __builtin_cpu_supports("avx2");
#else
  (void)portable;
#endif
}

int PairBatch::earliest_in_records(int n, bool shifted, const int* ids, const double* records,
                                   double ax, double ay, double avx, double avy, double t, double g,
                                   double& best) {
#ifdef GPF_RECORDS_AVX2
  // Tail calls only: the portable path lives in its own function, so that this one saves no
  // registers (that cost a tenth of the kernel's instructions per call).
  if (use_avx2)
    return shifted ? first_collision_in_records<true>(n, ids, records, sx_.data(), sy_.data(), ax,
                                                      ay, avx, avy, t, g, best)
                   : first_collision_in_records<false>(n, ids, records, nullptr, nullptr, ax, ay,
                                                       avx, avy, t, g, best);
#endif
  return earliest_in_records_portable(n, shifted, ids, records, ax, ay, avx, avy, t, g, best);
}

int PairBatch::earliest_in_records_portable(int n, bool shifted, const int* ids,
                                            const double* records, double ax, double ay, double avx,
                                            double avy, double t, double g, double& best) {
  for (int s = 0; s < n; ++s) {
    const double* r = records + static_cast<std::ptrdiff_t>(ids[s]) * kRecordDoubles;
    x_[s] = r[0], y_[s] = r[1], vx_[s] = r[2], vy_[s] = r[3], t_[s] = r[4];
  }
  return earliest(n, shifted, ax, ay, avx, avy, t, g, best);
}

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
