#include "stats/wave_field.hpp"

#include "common/channel_bins.hpp"

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <istream>
#include <numbers>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "engine/archive.hpp"

namespace gpf {
namespace {

constexpr char kMagic[9] = "GPFWAVE1";
constexpr std::uint64_t kVersion = 1;
constexpr double kRadius = 0.5;
constexpr double kDiskArea = std::numbers::pi / 4;

// The fraction of a disk beyond a cut at distance z r from its centre (0 <= z <= 1):
//   cap(z) = (acos z - z sqrt(1 - z^2)) / pi = sqrt(1 - z) G(z).
// std::acos per disk would cost more than all the rest of a sample. G is analytic on [0, 1]
// (cap vanishes like (1 - z)^3/2) but, like acos, has a branch point at z = -1; as a function
// of u = sqrt(1 + z) in [1, sqrt 2] it is smooth far around, and a polynomial of degree 10 in
// s = (u - centre) / half_width matches cap to 4e-16. No table: the same few operations for
// every disk, in vector registers. Fitted once, by interpolation at the Chebyshev points of
// [-1, 1] including its ends (so that a disk centred on an edge splits 1/2 : 1/2), in long double.
struct CapPolynomial {
  static constexpr int kDegree = 10;
  double centre, inv_half_width;
  double p[kDegree + 1];

  CapPolynomial() {
    using ld = long double;
    const ld pi = std::numbers::pi_v<ld>, lo = 1, hi = std::sqrt(ld(2));
    centre = double((lo + hi) / 2);
    inv_half_width = double(2 / (hi - lo));
    const auto g = [&](ld u) -> ld {
      const ld z = u * u - 1, w = 1 - z;
      if (w <= 0) return 0;
      return (std::acos(z) - z * std::sqrt(w * (1 + z))) / pi / std::sqrt(w);
    };
    constexpr int n = kDegree;
    ld chebyshev[n + 1] = {};
    for (int k = 0; k <= n; ++k) {
      for (int j = 0; j <= n; ++j) {
        const ld theta = pi * j / n, end = (j == 0 || j == n) ? ld(0.5) : ld(1);
        chebyshev[k] +=
            end * g((lo + hi) / 2 + (hi - lo) / 2 * std::cos(theta)) * std::cos(k * theta) * 2 / n;
      }
    }
    chebyshev[0] /= 2, chebyshev[n] /= 2;
    // Monomial coefficients in s from T_k = 2 s T_{k-1} - T_{k-2}.
    ld t[n + 1][n + 1] = {}, monomial[n + 1] = {};
    t[0][0] = 1, t[1][1] = 1;
    for (int k = 2; k <= n; ++k)
      for (int i = 0; i <= n; ++i) t[k][i] = (i > 0 ? 2 * t[k - 1][i - 1] : 0) - t[k - 2][i];
    for (int k = 0; k <= n; ++k)
      for (int i = 0; i <= n; ++i) monomial[i] += chebyshev[k] * t[k][i];
    for (int i = 0; i <= n; ++i) p[i] = double(monomial[i]);
  }

  // Estrin's scheme (independent pairs rather than one chain of ten), for a double or a
  // vector of them alike (GCC broadcasts the scalars), so that every path computes the same
  // bits: a = sqrt(1 - z), b = sqrt(1 + z). By reference: an AVX vector passed by value from
  // code built without AVX would change the calling convention.
  template <class V>
  [[gnu::always_inline]] void operator()(const V& a, const V& b, V& cap) const {
    const V s = (b - centre) * inv_half_width;
    const V s2 = s * s, s4 = s2 * s2, s8 = s4 * s4;
    const V p01 = p[0] + p[1] * s, p23 = p[2] + p[3] * s, p45 = p[4] + p[5] * s,
            p67 = p[6] + p[7] * s, p89 = p[8] + p[9] * s;
    cap = a * (((p01 + s2 * p23) + s4 * (p45 + s2 * p67)) + s8 * (p89 + s2 * p[10]));
  }
};

const CapPolynomial& cap_polynomial() {
  static const CapPolynomial polynomial;
  return polynomial;
}

// z clamped into [0, 1] by minsd / maxsd, as the vector paths do it.
inline double clamp_unit(double z) {
  const __m128d v = _mm_min_sd(_mm_max_sd(_mm_set_sd(z), _mm_setzero_pd()), _mm_set_sd(1.0));
  return _mm_cvtsd_f64(v);
}

double cap(double z) {
  z = clamp_unit(z);
  double f;
  cap_polynomial()(std::sqrt(1 - z), std::sqrt(1 + z), f);
  return f;
}

// The fraction of a disk left of a cut at offset u from its centre.
double left_fraction(double u) {
  const double f = cap(std::fabs(u) / kRadius);
  return u >= 0 ? 1 - f : f;
}

[[noreturn]] void bad(const std::string& what) {
  throw std::invalid_argument("WaveFieldConfig: " + what);
}

}  // namespace

WaveField::WaveField(const WaveFieldConfig& config) : cfg_(config) {
  const WaveFieldConfig& c = cfg_;
  if (!(c.length >= 1) || !std::isfinite(c.length)) bad("length must be finite and >= 1 d");
  if (!(c.width > 0) || !std::isfinite(c.width)) bad("width must be finite and > 0");
  if (c.bins < 1) bad("bins must be >= 1");
  if (!(c.settings.column_width > 0) || !std::isfinite(c.settings.column_width))
    bad("column_width must be finite and > 0");
  const double columns = column_count(c.length, c.settings.column_width);
  if (columns > 1e8) bad("column_width is too small for the length (more than 1e8 columns)");
  if (!(c.every >= 0) || !std::isfinite(c.every)) bad("every must be finite and >= 0");
  if (!std::isfinite(c.frame_velocity)) bad("frame_velocity must be finite");
  if (!std::isfinite(c.origin_time)) bad("origin_time must be finite");
  for (std::size_t b = 0; b < c.settings.bands.size(); ++b) {
    const auto [lo, hi] = c.settings.bands[b];
    if (!(lo >= 1 && lo <= hi && hi <= c.bins))
      bad("band " + std::to_string(b + 1) + " = [" + std::to_string(lo) + ", " +
          std::to_string(hi) + "] is not within bins [1, " + std::to_string(c.bins) + "]");
  }
  columns_ = static_cast<int>(columns);
  dx_ = c.length / columns_;
  inv_dx_ = 1 / dx_;
  bin_h_ = c.width / c.bins;

  band_lo_.push_back(0);
  band_hi_.push_back(c.bins - 1);
  for (const auto& [lo, hi] : c.settings.bands)
    band_lo_.push_back(lo - 1), band_hi_.push_back(hi - 1);
  // Groups: maximal runs of bins that no band edge separates.
  std::vector<bool> starts(c.bins + 1, false);
  for (std::size_t b = 0; b < band_lo_.size(); ++b)
    starts[band_lo_[b]] = starts[band_hi_[b] + 1] = true;
  group_of_bin_.resize(c.bins);
  int group = -1;
  for (int k = 0; k < c.bins; ++k) group_of_bin_[k] = group += starts[k] ? 1 : 0;
  groups_ = group + 1;
  for (std::size_t b = 0; b < band_lo_.size(); ++b) {
    band_first_group_.push_back(group_of_bin_[band_lo_[b]]);
    band_last_group_.push_back(group_of_bin_[band_hi_[b]]);
  }

  const std::size_t row_bytes = row_doubles() * sizeof(double) + sizeof(double) + sizeof(int64_t);
  max_rows_ = c.settings.max_bytes() / row_bytes;
  if (max_rows_ < 1)
    bad("max_megabytes: " + std::to_string(c.settings.max_bytes()) +
        " bytes hold less than one row (" + std::to_string(row_bytes) + " bytes)");
  acc_.assign(std::size_t(groups_) * (std::size_t(columns_) + 2) * 2, 0.0);
  own_.resize(kBlock + 4);
  step_.resize(kBlock + 4);
  beyond_.resize(kBlock + 4);
  farther_.resize(kBlock + 4);
  cap_polynomial();  // fitted now rather than inside the first sample
}

std::pair<int, int> WaveField::band_bins(int band) const {
  return {band_lo_.at(band) + 1, band_hi_.at(band) + 1};
}

double WaveField::band_height(int band) const {
  return (band_hi_.at(band) - band_lo_.at(band) + 1) * bin_h_;
}

// The accumulators of a group, [area, flux] per column slot: slot 0 and n + 1 are ghosts of the
// columns n - 1 and 0 (folded in after the disks), so that a disk's neighbours are always at
// its slot -1 and +1, without a wrap per disk.
namespace {

inline void add_share(double* slot, double share, __m128d unit_vx) {
  _mm_store_pd(slot, _mm_add_pd(_mm_load_pd(slot), _mm_mul_pd(_mm_set1_pd(share), unit_vx)));
}

// What the scatter needs of each disk of a block, for columns at least a radius wide (so that
// only the two edges of its column can cut a disk): the accumulator slot of its column, the
// step to the neighbour across the nearer edge (-2 or +2 doubles), the share beyond that edge,
// and the distance to the farther edge (it cuts too if below a radius: dx < d only).
struct WideParams {
  double shift, length, inv_dx, dx, last_column;
};
struct WideOut {
  std::int32_t* own;
  std::int32_t* step;
  double* beyond;
  double* farther;
};

// Computed four disks at a time, with SSE2 (two lanes, twice) or AVX2: lane for lane the same
// operations, so both give the same bits. No branch on the data: which edge is nearer, whether
// it cuts, are coin tosses for the predictor, while a share of 0 costs nothing.
void wide_kernel_sse2(const DiskState* d, int count, const WideParams& w, WideOut out) {
  const CapPolynomial cap = cap_polynomial();  // a copy: the stores below cannot alias it
  const __m128d shift = _mm_set1_pd(w.shift), length = _mm_set1_pd(w.length),
                inv_dx = _mm_set1_pd(w.inv_dx), dx = _mm_set1_pd(w.dx),
                last = _mm_set1_pd(w.last_column), zero = _mm_setzero_pd(), one = _mm_set1_pd(1);
  const __m128i two = _mm_set1_epi32(2), minus_four = _mm_set1_epi32(-4);
  for (int i = 0; i < count; i += 2) {
    __m128d x =
        _mm_sub_pd(_mm_unpacklo_pd(_mm_loadu_pd(&d[i].x), _mm_loadu_pd(&d[i + 1].x)), shift);
    x = _mm_add_pd(x, _mm_and_pd(_mm_cmplt_pd(x, zero), length));
    // Clamped into the columns (in this order NaN too): memory stays safe whatever x is.
    const __m128i c = _mm_cvttpd_epi32(_mm_max_pd(_mm_min_pd(_mm_mul_pd(x, inv_dx), last), zero));
    const __m128d to_left = _mm_sub_pd(x, _mm_mul_pd(_mm_cvtepi32_pd(c), dx));
    const __m128d to_right = _mm_sub_pd(dx, to_left);
    const __m128d left = _mm_cmplt_pd(to_left, to_right);
    const __m128d nearer = _mm_min_pd(to_left, to_right);
    const __m128d z = _mm_min_pd(_mm_max_pd(_mm_add_pd(nearer, nearer), zero), one);
    __m128d beyond;
    cap(_mm_sqrt_pd(_mm_sub_pd(one, z)), _mm_sqrt_pd(_mm_add_pd(one, z)), beyond);
    _mm_storeu_pd(out.beyond + i, beyond);
    _mm_storeu_pd(out.farther + i, _mm_max_pd(to_left, to_right));
    _mm_storel_epi64(reinterpret_cast<__m128i*>(out.own + i),
                     _mm_add_epi32(_mm_add_epi32(c, c), two));
    const __m128i left32 = _mm_shuffle_epi32(_mm_castpd_si128(left), _MM_SHUFFLE(2, 0, 2, 0));
    _mm_storel_epi64(reinterpret_cast<__m128i*>(out.step + i),
                     _mm_add_epi32(_mm_and_si128(left32, minus_four), two));
  }
}

[[gnu::target("avx2")]] void wide_kernel_avx2(const DiskState* d, int count, const WideParams& w,
                                              WideOut out) {
  const CapPolynomial cap = cap_polynomial();
  const __m256d shift = _mm256_set1_pd(w.shift), length = _mm256_set1_pd(w.length),
                inv_dx = _mm256_set1_pd(w.inv_dx), dx = _mm256_set1_pd(w.dx),
                last = _mm256_set1_pd(w.last_column), zero = _mm256_setzero_pd(),
                one = _mm256_set1_pd(1);
  const __m128i two = _mm_set1_epi32(2), minus_four = _mm_set1_epi32(-4);
  for (int i = 0; i < count; i += 4) {
    // x0 x1 | x2 x3 from the four records (the upper halves hold vx, unused here).
    const __m256d x01 = _mm256_unpacklo_pd(_mm256_loadu_pd(&d[i].x), _mm256_loadu_pd(&d[i + 1].x));
    const __m256d x23 =
        _mm256_unpacklo_pd(_mm256_loadu_pd(&d[i + 2].x), _mm256_loadu_pd(&d[i + 3].x));
    __m256d x = _mm256_sub_pd(_mm256_permute2f128_pd(x01, x23, 0x20), shift);
    x = _mm256_add_pd(x, _mm256_and_pd(_mm256_cmp_pd(x, zero, _CMP_LT_OQ), length));
    const __m128i c =
        _mm256_cvttpd_epi32(_mm256_max_pd(_mm256_min_pd(_mm256_mul_pd(x, inv_dx), last), zero));
    const __m256d to_left = _mm256_sub_pd(x, _mm256_mul_pd(_mm256_cvtepi32_pd(c), dx));
    const __m256d to_right = _mm256_sub_pd(dx, to_left);
    const __m256d left = _mm256_cmp_pd(to_left, to_right, _CMP_LT_OQ);
    const __m256d nearer = _mm256_min_pd(to_left, to_right);
    const __m256d z = _mm256_min_pd(_mm256_max_pd(_mm256_add_pd(nearer, nearer), zero), one);
    __m256d beyond;
    cap(_mm256_sqrt_pd(_mm256_sub_pd(one, z)), _mm256_sqrt_pd(_mm256_add_pd(one, z)), beyond);
    _mm256_storeu_pd(out.beyond + i, beyond);
    _mm256_storeu_pd(out.farther + i, _mm256_max_pd(to_left, to_right));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out.own + i),
                     _mm_add_epi32(_mm_add_epi32(c, c), two));
    const __m256i mask = _mm256_castpd_si256(left);
    const __m128i left32 = _mm_castps_si128(_mm_shuffle_ps(
        _mm_castsi128_ps(_mm256_castsi256_si128(mask)),
        _mm_castsi128_ps(_mm256_extracti128_si256(mask, 1)), _MM_SHUFFLE(2, 0, 2, 0)));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out.step + i),
                     _mm_add_epi32(_mm_and_si128(left32, minus_four), two));
  }
}

using WideKernel = void (*)(const DiskState*, int, const WideParams&, WideOut);

WideKernel wide_kernel() {
  static const WideKernel kernel =
      __builtin_cpu_supports("avx2") ? wide_kernel_avx2 : wide_kernel_sse2;
  return kernel;
}

}  // namespace

// A disk over several columns: the shares between consecutive column edges inside it, from the
// fraction left of each edge.
void WaveField::split_narrow(double x, double vx, double* acc) {
  const int n = columns_;
  const __m128d unit_vx = _mm_set_pd(vx, 1.0);
  long long k = static_cast<long long>(std::floor((x - kRadius) * inv_dx_)) + 1;  // first edge
  long long column = (k - 1) % n;  // the column left of it, wrapped
  if (column < 0) column += n;
  double left = 0;  // fraction left of edge k - 1 (the disk's left end, at first)
  for (; k * dx_ < x + kRadius; ++k) {
    const double here = left_fraction(k * dx_ - x);
    add_share(acc + 2 * (1 + column), here - left, unit_vx);
    left = here;
    if (++column == n) column = 0;
  }
  add_share(acc + 2 * (1 + column), 1 - left, unit_vx);
}

// The statistics' bin of a centre: floor(y / h), with its division, so that both agree at bin
// edges; clamped between walls, wrapped when periodic.
inline int WaveField::bin_of(double y) const {
  const double q = y / bin_h_;
  const int bins = cfg_.bins;
  if (q >= 0 && q < bins) [[likely]]
    return static_cast<int>(q);
  if (!std::isfinite(q)) return 0;  // a broken state: any valid bin will do
  if (!cfg_.periodic_y) return q < 0 ? 0 : bins - 1;
  const double k = std::fmod(std::floor(q), double(bins));
  const int bin = static_cast<int>(k < 0 ? k + bins : k);
  return bin < bins ? bin : 0;
}

// Columns at least a radius wide: the kernel's shares, block by block, into the accumulators.
// banded = false (band 0 alone): the bin does not matter.
template <bool banded>
void WaveField::add_wide(std::span<const DiskState> disks, double shift) {
  const WideKernel kernel = wide_kernel();
  const WideParams params{shift, cfg_.length, inv_dx_, dx_, double(columns_ - 1)};
  const WideOut out{own_.data(), step_.data(), beyond_.data(), farther_.data()};
  const std::size_t group_stride = 2 * (std::size_t(columns_) + 2);
  double* acc = acc_.data();
  const int* group_of_bin = group_of_bin_.data();
  for (std::size_t first = 0; first < disks.size(); first += kBlock) {
    const DiskState* d = disks.data() + first;
    const int count = static_cast<int>(std::min<std::size_t>(kBlock, disks.size() - first));
    const int whole = count & ~3;
    kernel(d, whole, params, out);
    if (whole < count) {  // the last one to three, padded with copies of the last
      DiskState pad[4];
      for (int k = 0; k < 4; ++k) pad[k] = d[std::min(whole + k, count - 1)];
      kernel(pad, 4, params,
             {out.own + whole, out.step + whole, out.beyond + whole, out.farther + whole});
    }
    for (int i = 0; i < count; ++i) {
      double* own = acc + out.own[i];
      if constexpr (banded) own += std::size_t(group_of_bin[bin_of(d[i].y)]) * group_stride;
      const __m128d unit_vx = _mm_set_pd(d[i].vx, 1.0);
      const double beyond = out.beyond[i];
      double rest = 1 - beyond;
      add_share(own + out.step[i], beyond, unit_vx);
      if (out.farther[i] < kRadius) [[unlikely]] {  // both edges cut: dx < d
        const double far_beyond = cap(out.farther[i] * (1 / kRadius));
        add_share(own - out.step[i], far_beyond, unit_vx);
        rest -= far_beyond;
      }
      add_share(own, rest, unit_vx);
    }
  }
}

void WaveField::add_narrow(std::span<const DiskState> disks, double shift) {
  const double L = cfg_.length;
  const std::size_t group_stride = 2 * (std::size_t(columns_) + 2);
  for (const DiskState& d : disks) {
    double x = d.x - shift;
    x += x < 0 ? L : 0.0;
    x -= x >= L ? L : 0.0;
    if (!(x >= 0 && x < L)) [[unlikely]] {  // not from states_at: wrapped the slow way
      if (!std::isfinite(x)) continue;
      x = std::fmod(x, L);
      if (x < 0) x += L;
    }
    split_narrow(x, d.vx, acc_.data() + std::size_t(group_of_bin_[bin_of(d.y)]) * group_stride);
  }
}

void WaveField::sample(double t, std::span<const DiskState> disks) {
  if (rows_ > 0 && t < time_[slot_of(rows_ - 1)])
    throw std::invalid_argument("WaveField::sample: times must not decrease");
  const double L = cfg_.length;
  // The frame's displacement reduced once; lab x in [0, L) then wraps with one comparison.
  double shift = std::fmod(cfg_.frame_velocity * (t - cfg_.origin_time), L);
  if (shift < 0) shift += L;
  if (!(shift < L)) shift = 0;
  std::fill(acc_.begin(), acc_.end(), 0.0);
  if (dx_ < kRadius)
    add_narrow(disks, shift);
  else if (groups_ > 1)
    add_wide<true>(disks, shift);
  else
    add_wide<false>(disks, shift);
  const int n = columns_;
  const std::size_t group_stride = 2 * (std::size_t(n) + 2);
  for (int g = 0; g < groups_; ++g) {
    double* a = acc_.data() + g * group_stride;
    a[2 * n] += a[0], a[2 * n + 1] += a[1];      // ghost of column n - 1
    a[2] += a[2 * n + 2], a[3] += a[2 * n + 3];  // ghost of column 0
  }
  const double* acc = acc_.data() + 2;  // column 0 of group 0

  // The new row: into a fresh slot while below max_rows, else over the oldest.
  std::size_t slot;
  const std::size_t rd = row_doubles();
  if (rows_ < max_rows_) {
    slot = rows_;
    if (data_.size() + rd > data_.capacity()) {
      // Grown by doubling, but never past the bound.
      const std::size_t reserve_rows = std::min(max_rows_, std::max<std::size_t>(16, 2 * rows_));
      data_.reserve(reserve_rows * rd);
      time_.reserve(reserve_rows);
      index_.reserve(reserve_rows);
    }
    data_.resize(data_.size() + rd);
    time_.push_back(0);
    index_.push_back(0);
    ++rows_;
  } else {
    slot = head_;
    head_ = head_ + 1 == max_rows_ ? 0 : head_ + 1;
  }
  time_[slot] = t;
  index_[slot] = static_cast<std::int64_t>(samples_++);
  double* row = data_.data() + slot * rd;
  for (std::size_t b = 0; b < band_lo_.size(); ++b) {
    double* nu = row + b * 2 * n;
    double* j = nu + n;
    const double scale = kDiskArea / (dx_ * band_height(int(b)));
    std::fill(nu, nu + 2 * n, 0.0);
    for (int g = band_first_group_[b]; g <= band_last_group_[b]; ++g) {
      const double* ag = acc + std::size_t(g) * group_stride;
      for (int c = 0; c < n; ++c) nu[c] += ag[2 * c], j[c] += ag[2 * c + 1];
    }
    for (int c = 0; c < n; ++c) nu[c] *= scale, j[c] *= scale;
  }
}

std::vector<double> WaveField::extract(int band, int quantity) const {
  if (band < 0 || band >= bands()) throw std::out_of_range("WaveField: no such band");
  const std::size_t n = columns_, rd = row_doubles();
  std::vector<double> out(rows_ * n);
  for (std::size_t r = 0; r < rows_; ++r) {
    const double* src = data_.data() + slot_of(r) * rd + (std::size_t(band) * 2 + quantity) * n;
    std::copy(src, src + n, out.begin() + r * n);
  }
  return out;
}

std::vector<double> WaveField::nu(int band) const {
  return extract(band, 0);
}
std::vector<double> WaveField::j(int band) const {
  return extract(band, 1);
}

std::vector<double> WaveField::times() const {
  std::vector<double> out(rows_);
  for (std::size_t r = 0; r < rows_; ++r) out[r] = time_[slot_of(r)];
  return out;
}

std::vector<std::int64_t> WaveField::sample_indices() const {
  std::vector<std::int64_t> out(rows_);
  for (std::size_t r = 0; r < rows_; ++r) out[r] = index_[slot_of(r)];
  return out;
}

namespace {

// The configuration as load() compares it.
void put_config(ArchiveWriter& w, const WaveFieldConfig& c, int columns) {
  w.put(c.length), w.put(c.width), w.put(std::uint64_t(c.periodic_y)), w.put(std::int64_t(c.bins));
  w.put(c.settings.column_width), w.put(std::int64_t(columns));
  std::vector<std::int32_t> bands;
  for (const auto& [lo, hi] : c.settings.bands) bands.push_back(lo), bands.push_back(hi);
  w.put(bands);
  w.put(c.every), w.put(c.frame_velocity), w.put(c.origin_time),
      w.put(std::uint64_t(c.settings.max_bytes()));
}

}  // namespace

void WaveField::save(std::ostream& out) const {
  ArchiveWriter w(out);
  w.tag(kMagic);
  w.put(kVersion);
  put_config(w, cfg_, columns_);
  // The rows oldest first, so that the ring's position is not part of the state.
  w.put(samples_);
  w.put(times());
  w.put(sample_indices());
  std::vector<double> rows(rows_ * row_doubles());
  for (std::size_t r = 0; r < rows_; ++r) {
    const double* src = data_.data() + slot_of(r) * row_doubles();
    std::copy(src, src + row_doubles(), rows.begin() + r * row_doubles());
  }
  w.put(rows);
  if (!w.good()) throw std::runtime_error("wave field checkpoint: write failed");
}

void WaveField::load(std::istream& in) {
  ArchiveReader r(in);
  r.expect(kMagic);
  if (r.value<std::uint64_t>() != kVersion)
    throw std::runtime_error("checkpoint: wave field written by another version of gpf");
  {
    std::ostringstream mine_stream;
    ArchiveWriter mine(mine_stream);
    put_config(mine, cfg_, columns_);
    const std::string expected = mine_stream.str();
    std::string got(expected.size(), '\0');
    in.read(got.data(), static_cast<std::streamsize>(got.size()));
    if (static_cast<std::size_t>(in.gcount()) != got.size())
      throw std::runtime_error("checkpoint: truncated");
    if (got != expected)
      throw std::runtime_error("wave field checkpoint: made with another configuration");
  }
  const auto samples = r.value<std::uint64_t>();
  auto times = r.value<std::vector<double>>();
  auto indices = r.value<std::vector<std::int64_t>>();
  auto rows = r.value<std::vector<double>>();
  const std::size_t n = times.size();
  if (n > max_rows_ || indices.size() != n || rows.size() != n * row_doubles() || samples < n)
    throw std::runtime_error("wave field checkpoint: inconsistent array sizes");
  samples_ = samples;
  rows_ = n;
  head_ = 0;
  time_ = std::move(times);
  index_ = std::move(indices);
  data_ = std::move(rows);
}

double wave_sampling_interval(std::span<const double> y, std::span<const double> vx, double width,
                              int bins, const std::vector<BinBand>& bands, double dx,
                              double frame_velocity) {
  std::vector<BinBand> all = bands;
  all.insert(all.begin(), BinBand{1, bins});
  double fastest = 0;
  for (const auto& [lo, hi] : all) {
    double n = 0, sum = 0, sum2 = 0;
    for (std::size_t i = 0; i < y.size(); ++i) {
      const int b = bin_index(y[i], width, bins) + 1;
      if (b < lo || b > hi) continue;
      n += 1, sum += vx[i], sum2 += vx[i] * vx[i];
    }
    if (n == 0) continue;
    const double mean = sum / n, sigma = std::sqrt(std::max(0.0, sum2 / n - mean * mean));
    fastest = std::max(fastest, std::fabs(mean - frame_velocity) + sigma);
  }
  return fastest > 0 ? dx / fastest : 0.0;
}

}  // namespace gpf
