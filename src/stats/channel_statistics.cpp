#include "stats/channel_statistics.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <istream>
#include <limits>
#include <numbers>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include "common/hard_disks.hpp"
#include "engine/archive.hpp"
#include "stats/run_summary.hpp"
#include "stats/tail_fit.hpp"
#include "stats/tail_mle.hpp"

namespace gpf {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = std::numbers::pi;
constexpr char kMagic[9] = "GPFCHST1";
// 4: fine u / sigma histograms to 15 sigma (StatsConfig::u_hist_bins, u_hist_max).
constexpr std::uint64_t kVersion = 4;
// u_min of tails/mle_*/alpha_umin, |u| / sigma (each moved to the nearest fine edge).
constexpr double kMleUMinGrid[] = {2, 2.5, 3, 3.5, 4, 4.5, 5, 5.5, 6, 6.5, 7, 7.5, 8};

// Central moments of u from its power sums about any origin.
struct Central {
  double mean = kNaN, m2 = kNaN, m3 = kNaN, m4 = kNaN;
};
Central central(double n, double s1, double s2, double s3, double s4) {
  Central c;
  if (!(n > 0)) return c;
  const double mu = s1 / n, e2 = s2 / n, e3 = s3 / n, e4 = s4 / n;
  c.mean = mu;
  c.m2 = e2 - mu * mu;
  c.m3 = e3 - 3 * mu * e2 + 2 * mu * mu * mu;
  c.m4 = e4 - 4 * mu * e3 + 6 * mu * mu * e2 - 3 * mu * mu * mu * mu;
  return c;
}

// floor(v) as an int for |v| < 2^31: std::floor is a call to libm without SSE4.1, and the
// statistics take several per disk and per collision.
inline int floor_int(double v) {
  const int k = int(v);
  return k - (v < double(k));
}

// Histogram slot of x: 0 underflow, 1..nb the bins of width h from lo, nb + 1 overflow (NaN
// counts as underflow). Equal to floor((x - lo) / h) + 1 clamped, without the floor.
inline int slot(double x, double lo, double h, int nb) {
  const double r = (x - lo) / h;
  return r >= 0 ? (r < nb ? int(r) + 1 : nb + 1) : 0;
}

// Two doubles in one SSE2 (or NEON) register. The sums whose channels sit side by side are
// added two at a time; each lane does the IEEE operations of the scalar code, so the bits are
// the same.
typedef double Double2 __attribute__((vector_size(16)));
inline Double2 load2(const double* p) {
  Double2 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store2(double* p, Double2 v) {
  std::memcpy(p, &v, sizeof v);
}

constexpr const char* kLowerBoundText =
    "1 where the blocking analysis found no plateau: the error beside it is a lower bound";
constexpr const char* kInefficiencyText =
    "statistical inefficiency of the error beside it: consecutive samples per independent one, "
    "p0 (err / err0)^2 from the blocking analysis (docs/model.md#errors)";

Observable make(std::string path, std::vector<std::size_t> shape, std::vector<double> values,
                std::string unit, std::string description) {
  return Observable{std::move(path), std::move(shape), std::move(values), std::move(unit),
                    std::move(description)};
}
Observable scalar(std::string path, double v, std::string unit, std::string description) {
  return make(std::move(path), {}, {v}, std::move(unit), std::move(description));
}

}  // namespace

ChannelStatistics::ChannelStatistics(const StatsConfig& stats, const EngineConfig& engine)
    : cfg_(stats), engine_(engine) {
  if (cfg_.bins < 1 || cfg_.u_hist_bins < 3 || cfg_.cx_hist_bins < 1 || cfg_.blocks < 2 ||
      !(cfg_.u_hist_max > 0) || !(cfg_.pair_resolution > 0) || !(cfg_.pair_range > 0) ||
      cfg_.pair_every < 0)
    throw std::invalid_argument("ChannelStatistics: bad StatsConfig");
  if (!(engine_.length > 0) || !(engine_.width > 0))
    throw std::invalid_argument("ChannelStatistics: channel length and width must be > 0");
  periodic_y_ = engine_.boundary_y == BoundaryY::periodic;
  bin_h_ = engine_.width / cfg_.bins;
  // Pairs are binned by their minimum-image |dx|, which never exceeds L / 2.
  pair_range_ = std::min(cfg_.pair_range, engine_.length / 2);
  n_dx_ = std::max(1, int(std::floor(pair_range_ / cfg_.pair_resolution + 1e-9)));
  pair_range_ = n_dx_ * cfg_.pair_resolution;
  if (cfg_.pair_every > 0) {
    pair_every_ = cfg_.pair_every;
  } else {
    const double partners = double(engine_.particles) / cfg_.bins * pair_range_ / engine_.length;
    pair_every_ = int(std::clamp(std::round(partners / kPairPartners), 1.0, 1e6));
  }
  const std::size_t bins = cfg_.bins;
  series_ = BlockSeries(bins * kBinChannels + kGlobalChannels, cfg_.blocks);
  ref_x_.assign(bins, 0.0);
  ref_set_.assign(bins, 0.0);
  hist_ux_.assign(bins * (cfg_.u_hist_bins + 2), 0.0);
  hist_uy_.assign(bins * (cfg_.u_hist_bins + 2), 0.0);
  hist_cx_.assign(bins * (cfg_.cx_hist_bins + 2), 0.0);
  pairs_.assign(bins * n_dx_ * kPairChannels, 0.0);
  pair_visits_.assign(bins, 0.0);
  if (cfg_.cx_max > cfg_.cx_min) {
    cx_lo_ = cfg_.cx_min;
    cx_hi_ = cfg_.cx_max;
    cx_range_set_ = true;
  }
}

void ChannelStatistics::begin(double time) {
  started_ = true;
  t_begin_ = t_last_ = time;
}

double ChannelStatistics::sampling_time() const {
  return t_last_ - t_begin_;
}

int ChannelStatistics::bin_of(double y) const {
  return bin_of_row(floor_int(y / bin_h_));
}

// Row k of height h wrapped (periodic) or clamped: bin_of((k + 0.5) * h) without its division.
int ChannelStatistics::bin_of_row(int k) const {
  if (periodic_y_) {
    k %= cfg_.bins;
    if (k < 0) k += cfg_.bins;
  }
  return std::clamp(k, 0, cfg_.bins - 1);
}

void ChannelStatistics::on_collision(const CollisionRecord& c) {
  if (summary_) summary_->record(c);
  if (!started_) return;
  double* g = series_.current() + global(0);
  if (c.tc_elastic) g[kTc] += 1;
  if (c.kind == CollisionKind::pair) {
    g[kPairs] += 1;
    g[kPairLoss] += c.energy_loss;
    g[kVirial] += c.dx * c.dpx + c.dy * c.dpy;
    add_virial(c);
    return;
  }
  g[kWalls] += 1;
  g[kWallLoss] += c.energy_loss;
  if (c.kind == CollisionKind::wall_low) {
    g[kLowDpx] += c.dpx;
    g[kLowDpy] += c.dpy;
  } else {
    g[kHighDpx] += c.dpx;
    g[kHighDpy] += c.dpy;
  }
}

// Shares r_a dp_b among the bins crossed by the segment from r_j to r_i, by length along y.
void ChannelStatistics::add_virial(const CollisionRecord& c) {
  static_assert(kVxy == kVxx + 1 && kVyx == kVxx + 2 && kVyy == kVxx + 3);
  const Double2 dp = {c.dpx, c.dpy};
  const Double2 vx = Double2{c.dx, c.dx} * dp, vy = Double2{c.dy, c.dy} * dp;  // r_x dp, r_y dp
  const double yi = c.y, yj = c.y - c.dy;  // yj may lie outside [0, W) with periodic y
  const double ya = std::min(yi, yj), yb = std::max(yi, yj), len = yb - ya;
  double* cur = series_.current();
  const auto row = [&](int k) { return cur + std::size_t(bin_of_row(k)) * kBinChannels; };
  const auto add = [](double* b, Double2 fx, Double2 fy) {
    store2(b + kVxx, load2(b + kVxx) + fx);
    store2(b + kVyx, load2(b + kVyx) + fy);
  };
  const int ka = floor_int(ya / bin_h_), kb = floor_int(yb / bin_h_);
  double* ba = row(ka);
  if (ka == kb) {
    // The two disks' bins at contact, for the bin-wise collision rate, are one: a count, so
    // + 2 is exactly + 1 + 1. The whole segment is in it, and 1 v is v.
    ba[kColl] += 2;
    add(ba, vx, vy);
    return;
  }
  double* bb = row(kb);
  ba[kColl] += 1;
  bb[kColl] += 1;
  if (!(len > 0)) {
    add(row(floor_int(yi / bin_h_)), vx, vy);
    return;
  }
  if (kb == ka + 1) {
    // A segment shorter than a bin crosses one edge: the loop below for two rows, whose bins
    // are known.
    const double edge = kb * bin_h_;
    const double lo_a = std::max(ya, ka * bin_h_), hi_a = std::min(yb, edge);
    const double lo_b = std::max(ya, edge), hi_b = std::min(yb, (kb + 1) * bin_h_);
    if (hi_a > lo_a) {
      const double f = (hi_a - lo_a) / len;
      add(ba, Double2{f, f} * vx, Double2{f, f} * vy);
    }
    if (hi_b > lo_b) {
      const double f = (hi_b - lo_b) / len;
      add(bb, Double2{f, f} * vx, Double2{f, f} * vy);
    }
    return;
  }
  for (int k = ka; k <= kb; ++k) {
    const double lo = std::max(ya, k * bin_h_), hi = std::min(yb, (k + 1) * bin_h_);
    if (hi > lo) {
      const double f = (hi - lo) / len;
      add(row(k), Double2{f, f} * vx, Double2{f, f} * vy);
    }
  }
}

void ChannelStatistics::sample(const Snapshot& s) {
  if (!started_) {
    begin(s.time);
    return;
  }
  const int n = int(s.x.size());
  const int bins = cfg_.bins;
  // Counting sort of the disks by bin: members of bin b are order_[start_[b] .. start_[b+1]).
  bin_index_.resize(n);
  start_.assign(bins + 1, 0);
  double q = 0;
  for (int i = 0; i < n; ++i) {
    bin_index_[i] = bin_of(s.y[i]);
    ++start_[bin_index_[i] + 1];
    q += s.vx[i];
  }
  q = n > 0 ? q / n : 0.0;
  const bool pair_sample = series_.samples() % std::uint64_t(pair_every_) == 0;
  for (int b = 0; b < bins; ++b) start_[b + 1] += start_[b];
  order_.resize(n);
  {
    std::vector<int>& fill = cursor_;
    fill.assign(start_.begin(), start_.end() - 1);
    for (int i = 0; i < n; ++i) order_[fill[bin_index_[i]]++] = i;
  }
  if (!cx_range_set_ && n > 0) {
    double spread = 0;
    for (int i = 0; i < n; ++i) spread = std::max(spread, std::abs(s.vx[i] - q));
    const double half = spread > 0 ? 2.5 * spread : 1.0;
    cx_lo_ = q - half;
    cx_hi_ = q + half;
    cx_range_set_ = true;
  }
  u_.resize(2 * std::size_t(n));
  double* cur = series_.current();
  const double* tot = series_.totals();
  const int hb = cfg_.u_hist_bins, cb = cfg_.cx_hist_bins;
  const double hx = 2 * cfg_.u_hist_max / hb;
  const double hc = (cx_hi_ - cx_lo_) / cb;
  for (int b = 0; b < bins; ++b) {
    const int* m = order_.data() + start_[b];
    const int nb = start_[b + 1] - start_[b];
    if (nb == 0) continue;
    double mean_x = 0;
    for (int k = 0; k < nb; ++k) mean_x += s.vx[m[k]];
    mean_x /= nb;
    if (!ref_set_[b]) ref_x_[b] = mean_x, ref_set_[b] = 1;
    const double ref = ref_x_[b];
    const double origin = cfg_.mean == FluctuationMean::bin_instantaneous   ? mean_x
                          : cfg_.mean == FluctuationMean::bin_time_averaged ? ref
                                                                            : q;
    double* c = cur + std::size_t(b) * kBinChannels;
    c[kN] += nb;
    // The sums of this bin in locals (stores through c might alias s.vx, so the compiler would
    // keep them in memory), added once: the channels are 0 before, so the bits are the same.
    // x and y go side by side in the two lanes of a Double2, each lane the scalar arithmetic:
    // c_y = v_y - 0 and u_y = v_y - 0 are v_y, bit for bit.
    Double2 sc = {0, 0}, scc = {0, 0}, su = {0, 0}, suu = {0, 0}, suuu = {0, 0}, suuuu = {0, 0};
    double suxy = 0;
    const Double2 ref_c = {ref, 0.0}, ref_u = {origin, 0.0};
    const double* vx = s.vx.data();
    const double* vy = s.vy.data();
    double* us = u_.data();
    for (int k = 0; k < nb; ++k) {
      const int i = m[k];
      const Double2 v = {vx[i], vy[i]};
      const Double2 cv = v - ref_c, uv = v - ref_u;
      store2(us + 2 * i, uv);
      sc += cv;
      scc += cv * cv;
      const Double2 u2 = uv * uv;
      su += uv;
      suu += u2;
      suxy += uv[0] * uv[1];
      suuu += u2 * uv;
      suuuu += u2 * u2;
    }
    c[kCx] += sc[0];
    c[kCy] += sc[1];
    c[kCxx] += scc[0];
    c[kCyy] += scc[1];
    c[kUx] += su[0];
    c[kUy] += su[1];
    c[kUxx] += suu[0];
    c[kUyy] += suu[1];
    c[kUxy] += suxy;
    c[kUxxx] += suuu[0];
    c[kUyyy] += suuu[1];
    c[kUxxxx] += suuuu[0];
    c[kUyyyy] += suuuu[1];
    // Running mean and sigma of u in this bin, this sample included.
    const double* t = tot + std::size_t(b) * kBinChannels;
    const double cnt = t[kN] + c[kN];
    const double mux = (t[kUx] + c[kUx]) / cnt, muy = (t[kUy] + c[kUy]) / cnt;
    const double sx = std::sqrt((t[kUxx] + c[kUxx]) / cnt - mux * mux);
    const double sy = std::sqrt((t[kUyy] + c[kUyy]) / cnt - muy * muy);
    double* hux = hist_ux_.data() + std::size_t(b) * (hb + 2);
    double* huy = hist_uy_.data() + std::size_t(b) * (hb + 2);
    double* hcx = hist_cx_.data() + std::size_t(b) * (cb + 2);
    const double lo = -cfg_.u_hist_max;
    for (int k = 0; k < nb; ++k) {
      const int i = m[k];
      // sigma = 0 (a lone disk about its own mean): no scale yet, nothing to histogram.
      if (sx > 0) hux[slot((us[2 * i] - mux) / sx, lo, hx, hb)] += 1;
      if (sy > 0) huy[slot((us[2 * i + 1] - muy) / sy, lo, hx, hb)] += 1;
      hcx[slot(vx[i], cx_lo_, hc, cb)] += 1;
    }
    if (pair_sample) {
      pair_visits_[b] += nb;
      fill_pairs(s, b, m, nb);
    }
  }
  if (pair_sample) ++pair_samples_;
  double* g = cur + global(0);
  g[kSamples] += 1;
  g[kDuration] += s.time - t_last_;
  g[kQ] += q;
  series_.end_sample();
  t_last_ = s.time;
}

// Pairs of one bin with minimum-image |dx| < R: sorted by x, each disk looks forward (with
// wrap-around) until R. Since R <= L / 2 every such pair is met exactly once.
void ChannelStatistics::fill_pairs(const Snapshot& s, int bin, const int* members, int count) {
  if (count < 2) return;
  // Sort (x, index) records rather than indices through s.x: contiguous, ~2x faster.
  by_x_.resize(count);
  for (int k = 0; k < count; ++k) by_x_[k] = {s.x[members[k]], members[k]};
  std::sort(by_x_.begin(), by_x_.end(), [](const XIndex& a, const XIndex& b) {
    return a.x < b.x || (a.x == b.x && a.i < b.i);
  });
  const double L = s.length > 0 ? s.length : engine_.length;
  // The sorted disks twice over, the second time shifted by L: a disk's partners beyond the end
  // (across the periodic edge) are then further along the same arrays, and its partners within R
  // are one run, found by a pointer that only moves forward (x sorted, so the run's end never
  // moves back). The pair loop then has no branch but its exit, which matters because pair
  // counting is most of the cost of sampling a dense channel. Same pairs, same differences, same
  // order of sums as a scan that tests for the wrap at every partner.
  const int twice = 2 * count;
  sorted_x_.resize(twice);
  sorted_u_.resize(2 * twice);
  for (int c = 0; c < count; ++c) {
    const int j = by_x_[c].i;
    sorted_x_[c] = by_x_[c].x;
    sorted_x_[c + count] = by_x_[c].x + L;
    sorted_u_[2 * c] = sorted_u_[2 * (c + count)] = u_[2 * j];
    sorted_u_[2 * c + 1] = sorted_u_[2 * (c + count) + 1] = u_[2 * j + 1];
  }
  const double* x = sorted_x_.data();
  const double* u = sorted_u_.data();
  const double inv_res = 1 / cfg_.pair_resolution;
  double* acc = pairs_.data() + std::size_t(bin) * n_dx_ * kPairChannels;
  int end = 1;
  for (int a = 0; a < count; ++a) {
    const double xa = x[a];
    const Double2 ua = load2(u + 2 * a), ua_swapped = {ua[1], ua[0]};
    end = std::max(end, a + 1);
    while (end < a + count && x[end] - xa < pair_range_) ++end;
    for (int c = a + 1; c < end; ++c) {
      const int k = std::min(int((x[c] - xa) * inv_res), n_dx_ - 1);
      double* p = acc + std::size_t(k) * kPairChannels;
      const Double2 uc = load2(u + 2 * c);
      const Double2 same = ua * uc;           // u_x,a u_x,c and u_y,a u_y,c
      const Double2 cross = ua_swapped * uc;  // u_y,a u_x,c and u_x,a u_y,c
      const double xy = 0.5 * (cross[1] + cross[0]);
      store2(p + kPairCount, load2(p + kPairCount) + Double2{1.0, same[0]});
      store2(p + kPyy, load2(p + kPyy) + Double2{same[1], xy});
      store2(p + kPx, load2(p + kPx) + (ua + uc));
    }
  }
}

// Everything a bin reports, from one set of sums (the whole run or one block).
struct ChannelStatistics::BinEstimate {
  double nu, Ux, Uy, T, Txx, Tyy, Txy, skew_x, skew_y, kurt_x, kurt_y, exkurt_x, exkurt_y;
  double pk_xx, pk_xy, pk_yy, pc_xx, pc_xy, pc_yx, pc_yy;
  double mean_ux, mean_uy;  // time average of u (0 in bin_instantaneous)
  double collision_rate, Kn, Kn_enskog;
};

ChannelStatistics::BinEstimate ChannelStatistics::bin_estimate(const double* sums, int b) const {
  const double L = engine_.length, W = engine_.width, h = bin_h_;
  const double* c = sums + std::size_t(b) * kBinChannels;
  const double* gl = sums + global(0);
  const double n = c[kN], samples = gl[kSamples], dur = gl[kDuration];
  BinEstimate e;
  const double area = L * h;
  e.nu = samples > 0 ? n / samples * kPi / 4 / area : kNaN;
  const Central x = central(n, c[kUx], c[kUxx], c[kUxxx], c[kUxxxx]);
  const Central y = central(n, c[kUy], c[kUyy], c[kUyyy], c[kUyyyy]);
  e.Ux = n > 0 ? ref_x_[b] + c[kCx] / n : kNaN;
  e.Uy = n > 0 ? c[kCy] / n : kNaN;
  e.Txx = x.m2;
  e.Tyy = y.m2;
  e.Txy = n > 0 ? c[kUxy] / n - x.mean * y.mean : kNaN;
  e.T = (e.Txx + e.Tyy) / 2;
  e.skew_x = x.m3 / std::pow(x.m2, 1.5);
  e.skew_y = y.m3 / std::pow(y.m2, 1.5);
  e.kurt_x = x.m4 / (x.m2 * x.m2);
  e.kurt_y = y.m4 / (y.m2 * y.m2);
  e.exkurt_x = e.kurt_x - 3;
  e.exkurt_y = e.kurt_y - 3;
  const double density = samples > 0 ? n / samples / area : kNaN;
  e.pk_xx = density * e.Txx;
  e.pk_xy = density * e.Txy;
  e.pk_yy = density * e.Tyy;
  const double vnorm = dur > 0 ? 1 / (area * dur) : kNaN;
  e.pc_xx = c[kVxx] * vnorm;
  e.pc_xy = c[kVxy] * vnorm;
  e.pc_yx = c[kVyx] * vnorm;
  e.pc_yy = c[kVyy] * vnorm;
  // Collisions per disk and unit time in the bin, and the mean free path from them with the
  // mean speed of a Maxwellian at the bin's temperature, sqrt(pi T / 2) in two dimensions.
  const double disks = samples > 0 ? n / samples : kNaN;
  e.collision_rate = dur > 0 && disks > 0 ? c[kColl] / (dur * disks) : kNaN;
  e.Kn = std::sqrt(kPi * e.T / 2) / e.collision_rate / W;
  // Undefined (not infinite) in a bin no disk centre can reach, as every value of such a bin.
  e.Kn_enskog = e.nu > 0 ? kPi / (8 * std::numbers::sqrt2 * e.nu * henderson_g0(e.nu)) / W : kNaN;
  e.mean_ux = x.mean;
  e.mean_uy = y.mean;
  return e;
}

namespace {

// The fine uniform histogram of u / sigma: its bin count, bin width and edges, which the
// velocity densities, the tail fits and the Gaussianity read alike.
struct FineBins {
  int count;
  double width;
  std::vector<double> edges;
};
FineBins fine_bins(const StatsConfig& cfg) {
  FineBins f{cfg.u_hist_bins, 2 * cfg.u_hist_max / cfg.u_hist_bins, {}};
  f.edges.resize(f.count + 1);
  for (int k = 0; k <= f.count; ++k) f.edges[k] = -cfg.u_hist_max + k * f.width;
  return f;
}

}  // namespace

std::string ChannelStatistics::fluctuation_note() const {
  return " (u_x = c_x - " + std::string(name_of(cfg_.mean)) + " mean, u_y = c_y; central)";
}

// One function per group of observables, in the order run.h5 lists them.
std::vector<Observable> ChannelStatistics::results() const {
  std::vector<Observable> out;
  add_profiles(out);
  add_velocity_distributions(out);
  add_tail_fits(out);
  add_tail_mle(out);
  add_gaussianity(out);
  add_correlations(out);
  add_system(out);
  add_sampling(out);
  return out;
}

// The bin-wise profiles, each with its blocking error.
void ChannelStatistics::add_profiles(std::vector<Observable>& out) const {
  const int bins = cfg_.bins;
  const std::size_t nbins = bins;
  const double h = bin_h_;
  const UnitNames u = unit_names(engine_.gravity > 0);
  const auto profile = [&](const std::string& name, double BinEstimate::*field,
                           const std::string& unit, const std::string& what) {
    std::vector<double> v(nbins), err(nbins), bound(nbins), ineff(nbins);
    for (int b = 0; b < bins; ++b) {
      v[b] = bin_estimate(series_.totals(), b).*field;
      const BlockError e =
          series_.blocking([&](const double* s) { return bin_estimate(s, b).*field; });
      err[b] = e.error;
      bound[b] = e.lower_bound;
      ineff[b] = e.inefficiency;
    }
    out.push_back(make("profiles/" + name, {nbins}, std::move(v), unit, what));
    out.push_back(make("profiles/" + name + "_err", {nbins}, std::move(err), unit,
                       "standard error of profiles/" + name + " from a blocking analysis"));
    out.push_back(make("profiles/" + name + "_err_lower_bound", {nbins}, std::move(bound), "1",
                       kLowerBoundText));
    out.push_back(make("profiles/" + name + "_err_inefficiency", {nbins}, std::move(ineff), "1",
                       kInefficiencyText));
  };

  {
    std::vector<double> y(nbins);
    for (int b = 0; b < bins; ++b) y[b] = (b + 0.5) * h;
    out.push_back(
        make("profiles/y", {nbins}, std::move(y), u.length, "bin centres across the width"));
  }
  const std::string fl = fluctuation_note();
  profile("nu", &BinEstimate::nu, "1", "area fraction: <disk centres in bin> pi d^2/4 / (L dy)");
  profile("Ux", &BinEstimate::Ux, u.velocity, "time-averaged mean streamwise velocity");
  profile("Uy", &BinEstimate::Uy, u.velocity, "time-averaged mean wall-normal velocity");
  profile("T", &BinEstimate::T, u.temperature, "granular temperature (Txx + Tyy) / 2" + fl);
  profile("Txx", &BinEstimate::Txx, u.temperature, "<u_x^2>" + fl);
  profile("Tyy", &BinEstimate::Tyy, u.temperature, "<u_y^2>" + fl);
  profile("Txy", &BinEstimate::Txy, u.temperature, "<u_x u_y>" + fl);
  profile("skew_ux", &BinEstimate::skew_x, "1", "skewness m3 / m2^1.5 of u_x" + fl);
  profile("skew_uy", &BinEstimate::skew_y, "1", "skewness m3 / m2^1.5 of u_y" + fl);
  profile("kurt_ux", &BinEstimate::kurt_x, "1", "kurtosis m4 / m2^2 of u_x (3: Gaussian)" + fl);
  profile("kurt_uy", &BinEstimate::kurt_y, "1", "kurtosis m4 / m2^2 of u_y (3: Gaussian)" + fl);
  const std::string kin = "kinetic stress n <u_a u_b>, pressure sign" + fl;
  const std::string col =
      "collisional stress sum f r_a dp_b / (L dy t_s), r = r_i - r_j, f = fraction of the "
      "contact segment in the bin";
  profile("stress_kinetic_xx", &BinEstimate::pk_xx, u.stress, kin);
  profile("stress_kinetic_xy", &BinEstimate::pk_xy, u.stress, kin);
  profile("stress_kinetic_yy", &BinEstimate::pk_yy, u.stress, kin);
  profile("stress_collisional_xx", &BinEstimate::pc_xx, u.stress, col);
  profile("stress_collisional_xy", &BinEstimate::pc_xy, u.stress, col + " (a = x, b = y)");
  profile("stress_collisional_yx", &BinEstimate::pc_yx, u.stress, col + " (a = y, b = x)");
  profile("stress_collisional_yy", &BinEstimate::pc_yy, u.stress, col);
  profile("collision_rate", &BinEstimate::collision_rate, u.rate,
          "pair collisions per disk and unit time of the disks in the bin");
  profile("Kn", &BinEstimate::Kn, "1",
          "measured Knudsen number l_f / W, l_f = sqrt(pi T / 2) / collision_rate in the bin");
  profile("Kn_enskog", &BinEstimate::Kn_enskog, "1",
          "l_f / W from Enskog's l_f = pi d / (8 sqrt2 nu g0) at the bin's nu, Henderson g0");
  profile("mean_ux", &BinEstimate::mean_ux, u.velocity,
          "time average of u_x before centring (0 in bin_instantaneous)");
}

// Velocity distributions: u / sigma on widening bins with the fine counts, and c_x.
void ChannelStatistics::add_velocity_distributions(std::vector<Observable>& out) const {
  const int bins = cfg_.bins;
  const std::size_t nbins = bins;
  const UnitNames u = unit_names(engine_.gravity > 0);
  const std::string mode(name_of(cfg_.mean));
  const FineBins fine = fine_bins(cfg_);
  const int hb = fine.count, cb = cfg_.cx_hist_bins;
  const double hx = fine.width, hc = (cx_hi_ - cx_lo_) / cb;
  const std::vector<double>& fine_edges = fine.edges;
  const std::vector<int> wide =
      widening_bins(hb, cfg_.u_hist_max, cfg_.vdf_fine_until, cfg_.vdf_growth);
  const std::size_t nw = wide.size() - 1;
  {
    std::vector<double> edges(nw + 1);
    for (std::size_t j = 0; j <= nw; ++j) edges[j] = fine_edges[wide[j]];
    out.push_back(make("vdf/edges_u", {nw + 1}, std::move(edges), "1",
                       "bin edges of u / sigma of vdf/ux and vdf/uy: the fine bins while |u| / "
                       "sigma < 3, then widths growing ~12 % per bin"));
    out.push_back(make("vdf/edges_u_fine", {std::size_t(hb + 1)}, fine_edges, "1",
                       "bin edges of u / sigma of the fine uniform histograms vdf/ux_counts and "
                       "vdf/uy_counts"));
    std::vector<double> ec(cb + 1);
    for (int k = 0; k <= cb; ++k) ec[k] = cx_lo_ + k * hc;
    out.push_back(
        make("vdf/edges_cx", {std::size_t(cb + 1)}, std::move(ec), u.velocity, "bin edges of c_x"));
  }
  const std::string hnote =
      " per bin, normalised density of (u - mu) / sigma with the bin's running mean and sigma;"
      " u_x about the " +
      mode + " mean";
  // u / sigma: the density on the widening bins of vdf/edges_u, P(0) from the fine centre bins
  // (an edge at 0: the mean of the two beside it), and the raw fine counts.
  const auto velocity_density = [&](const std::vector<double>& hist, const std::string& name,
                                    const std::string& what) {
    std::vector<double> p(nbins * nw, kNaN), outside(nbins, kNaN), p0(nbins, kNaN);
    for (int b = 0; b < bins; ++b) {
      const double* hh = hist.data() + std::size_t(b) * (hb + 2);
      double total = 0;
      for (int k = 0; k < hb + 2; ++k) total += hh[k];
      if (total <= 0) continue;
      for (std::size_t j = 0; j < nw; ++j) {
        double n = 0;
        for (int k = wide[j]; k < wide[j + 1]; ++k) n += hh[k + 1];
        p[b * nw + j] = n / (total * (fine_edges[wide[j + 1]] - fine_edges[wide[j]]));
      }
      outside[b] = (hh[0] + hh[hb + 1]) / total;
      p0[b] = (hb % 2 ? hh[hb / 2 + 1] : 0.5 * (hh[hb / 2] + hh[hb / 2 + 1])) / (total * hx);
    }
    out.push_back(make("vdf/" + name, {nbins, nw}, std::move(p), "1", what));
    out.push_back(make("vdf/" + name + "_outside", {nbins}, std::move(outside), "1",
                       "fraction of vdf/" + name + " samples outside the histogram range"));
    out.push_back(make("vdf/" + name + "_P0", {nbins}, std::move(p0), "1",
                       "vdf/" + name + " at u = 0 (fine centre bins), for plots of P / P(0)"));
    out.push_back(make("vdf/" + name + "_counts", {nbins, std::size_t(hb + 2)}, hist, "1",
                       "visits per fine bin of vdf/edges_u_fine, column 0 the underflow and the "
                       "last column the overflow, for refits"));
  };
  velocity_density(hist_ux_, "ux", "P(u_x / sigma_x)" + hnote);
  velocity_density(hist_uy_, "uy", "P(u_y / sigma_y)" + hnote);
  {
    std::vector<double> p(nbins * cb, kNaN), outside(nbins, kNaN);
    for (int b = 0; b < bins; ++b) {
      const double* hh = hist_cx_.data() + std::size_t(b) * (cb + 2);
      double total = 0;
      for (int k = 0; k < cb + 2; ++k) total += hh[k];
      if (total <= 0) continue;
      for (int k = 0; k < cb; ++k) p[b * cb + k] = hh[k + 1] / (total * hc);
      outside[b] = (hh[0] + hh[cb + 1]) / total;
    }
    out.push_back(make("vdf/cx", {nbins, std::size_t(cb)}, std::move(p), u.inverse_velocity,
                       "P(c_x) per bin, normalised density of the lab-frame streamwise velocity"));
    out.push_back(make("vdf/cx_outside", {nbins}, std::move(outside), "1",
                       "fraction of vdf/cx samples outside the histogram range"));
  }
}

// Least-squares power-law fits of each tail.
void ChannelStatistics::add_tail_fits(std::vector<Observable>& out) const {
  const int bins = cfg_.bins;
  const std::size_t nbins = bins;
  const FineBins fine = fine_bins(cfg_);
  const int hb = fine.count;
  const double hx = fine.width;
  const auto tails = [&](const std::vector<double>& hist, const std::string& comp, int sign) {
    const std::string side = comp + (sign > 0 ? "_pos" : "_neg");
    std::vector<double> alpha(nbins), err(nbins), range(2 * nbins), chi2(nbins), ag(nbins);
    // The least-squares fit stops at the first bin under tail_min_count counts, so it reads
    // the fine counts merged into uniform bins of ~tail_fit_width (whole fine bins, an edge
    // kept at 0), as wide as the histograms' bins were when the fit was made.
    int merge = std::max(1, int(std::lround(cfg_.tail_fit_width / hx)));
    while (hb % merge || (hb / merge) % 2 != hb % 2) --merge;
    const int mb = hb / merge;
    std::vector<double> merged(mb);
    for (int b = 0; b < bins; ++b) {
      const double* fine = hist.data() + std::size_t(b) * (hb + 2) + 1;
      for (int k = 0; k < mb; ++k) {
        merged[k] = 0;
        for (int j = 0; j < merge; ++j) merged[k] += fine[k * merge + j];
      }
      const TailFit f = fit_power_tail(merged.data(), mb, cfg_.u_hist_max, sign, cfg_.tail_start,
                                       cfg_.tail_min_count, cfg_.tail_min_points);
      alpha[b] = f.alpha;
      err[b] = f.alpha_err;
      range[2 * b] = f.from;
      range[2 * b + 1] = f.to;
      chi2[b] = f.chi2_per_dof;
      ag[b] = f.alpha_gaussian;
    }
    const std::string what = "power-law exponent of P(u_" + comp + ") ~ |u|^-alpha, " +
                             (sign > 0 ? "positive" : "negative") +
                             " tail, weighted least squares on log-log (NaN: refused)";
    out.push_back(make("tails/alpha_" + side, {nbins}, std::move(alpha), "1", what));
    out.push_back(make("tails/alpha_" + side + "_err", {nbins}, std::move(err), "1",
                       "error of tails/alpha_" + side + ", scaled by sqrt(chi2/dof) if > 1"));
    out.push_back(make("tails/range_" + side, {nbins, 2}, std::move(range), "1",
                       "|u| / sigma range of the fit (outer bin edges)"));
    out.push_back(make("tails/chi2_" + side, {nbins}, std::move(chi2), "1",
                       "chi2 per degree of freedom of the log-log line, counting errors"));
    out.push_back(make("tails/alpha_gaussian_" + side, {nbins}, std::move(ag), "1",
                       "alpha the same fit gives for a Gaussian over the same range; the tail "
                       "is over-populated if tails/alpha_" +
                           side + " is significantly smaller"));
  };
  tails(hist_ux_, "x", +1);
  tails(hist_ux_, "x", -1);
  tails(hist_uy_, "y", +1);
  tails(hist_uy_, "y", -1);
}

void ChannelStatistics::add_tail_mle(std::vector<Observable>& out) const {
  const FineBins fine = fine_bins(cfg_);
  const int hb = fine.count;
  const std::vector<double>& fine_edges = fine.edges;
  // Maximum-likelihood tails (stats/tail_mle.hpp) on the fine counts of each side from u = 0
  // outward, the overflow beyond u_hist_max the open last bin: u_min by the KS distance, and
  // alpha at each u_min of a fixed grid beside the alpha a Gaussian gives there.
  const int start = (hb + 1) / 2;  // the first fine edge at or above 0
  const int side_bins = hb - start;
  std::vector<double> side_edges(side_bins + 1);
  for (int k = 0; k <= side_bins; ++k) side_edges[k] = fine_edges[start + k];
  std::vector<double> grid;
  for (double umin : kMleUMinGrid) {
    double nearest = side_edges.front();
    for (double e : side_edges)
      if (std::abs(e - umin) < std::abs(nearest - umin)) nearest = e;
    grid.push_back(nearest);
  }
  const std::size_t ng = grid.size();
  {
    std::vector<double> gauss(side_bins), ag(ng);
    for (int k = 0; k < side_bins; ++k)
      gauss[k] = gaussian_bin_probability(side_edges[k], side_edges[k + 1]);
    const double beyond = 0.5 * std::erfc(side_edges.back() / std::numbers::sqrt2);
    for (std::size_t j = 0; j < ng; ++j)
      ag[j] = fit_power_law_at(side_edges, gauss, beyond, grid[j], 0).alpha;
    out.push_back(make("tails/mle_umin", {ng}, grid, "1",
                       "u_min grid (|u| / sigma, fine edges) of tails/mle_*/alpha_umin"));
    out.push_back(make("tails/mle_alpha_umin_gaussian", {ng}, std::move(ag), "1",
                       "maximum-likelihood power-law exponent of a unit Gaussian's exact fine "
                       "bin probabilities above each tails/mle_umin"));
  }
  for (const auto& [hist, comp] : {std::pair{&hist_ux_, "x"}, std::pair{&hist_uy_, "y"}})
    for (int sign : {+1, -1}) add_tail_mle_side(out, *hist, comp, sign, side_edges, grid);
}

// One side of one component's tails, bin by bin: the fit of tail_mle.hpp and alpha at each u_min
// of the grid.
void ChannelStatistics::add_tail_mle_side(std::vector<Observable>& out,
                                          const std::vector<double>& hist, const std::string& comp,
                                          int sign, const std::vector<double>& side_edges,
                                          const std::vector<double>& grid) const {
  const int bins = cfg_.bins;
  const std::size_t nbins = bins;
  const int hb = cfg_.u_hist_bins;
  const int start = (hb + 1) / 2;  // the first fine edge at or above 0
  const int side_bins = hb - start;
  const std::size_t ng = grid.size();
  const std::string side = "tails/mle_" + comp + (sign > 0 ? "_pos" : "_neg");
  constexpr int kFields = 12;
  static constexpr const char* names[kFields] = {
      "alpha",  "alpha_err", "alpha_err_fisher", "u_min",         "tail_count",   "ks",
      "lambda", "b",         "lr_exponential",   "p_exponential", "lr_stretched", "p_stretched"};
  std::vector<std::vector<double>> v(kFields, std::vector<double>(nbins, kNaN));
  std::vector<double> au(nbins * ng, kNaN), au_err(nbins * ng, kNaN);
  std::vector<double> counts(side_bins);
  for (int b = 0; b < bins; ++b) {
    const double* hh = hist.data() + std::size_t(b) * (hb + 2);
    for (int k = 0; k < side_bins; ++k)
      counts[k] = sign > 0 ? hh[start + k + 1] : hh[hb - start - k];
    const double overflow = sign > 0 ? hh[hb + 1] : hh[0];
    TailMleOptions o;
    o.bootstrap = cfg_.tail_bootstrap;
    // Its own fixed seed per bin and side: the same counts give the same errors.
    o.seed = 1 + 4 * std::uint64_t(b) + (comp == "y" ? 2 : 0) + (sign > 0 ? 0 : 1);
    const TailMleFit f = fit_tail_mle(side_edges, counts, overflow, o);
    const double fields[kFields] = {
        f.alpha,  f.alpha_err, f.alpha_err_fisher, f.u_min,         f.tail_count,   f.ks,
        f.lambda, f.b,         f.lr_exponential,   f.p_exponential, f.lr_stretched, f.p_stretched};
    for (int i = 0; i < kFields; ++i) v[i][b] = fields[i];
    for (std::size_t j = 0; j < ng; ++j) {
      const PowerLawAt a =
          fit_power_law_at(side_edges, counts, overflow, grid[j], cfg_.tail_min_count);
      au[b * ng + j] = a.alpha;
      au_err[b * ng + j] = a.alpha_err;
    }
  }
  const std::string tail = std::string(sign > 0 ? "positive" : "negative") + " tail of u_" + comp +
                           " / sigma, fine counts, power law above u_min";
  const TailMleOptions defaults;
  const auto num = [](double x) {
    std::ostringstream t;
    t << x;
    return t.str();
  };
  const std::string what[kFields] = {
      "maximum-likelihood exponent alpha of P ~ |u|^-alpha (NaN: refused, too few counts)",
      "bootstrap standard deviation of alpha, u_min re-selected per resample (NaN: no "
      "bootstrap, below " +
          num(defaults.bootstrap_min_count) + " tail counts or [stats] tail_bootstrap < 2)",
      "error of alpha from the observed Fisher information at u_min",
      "lower edge of the fit, chosen by the smallest Kolmogorov-Smirnov distance in [" +
          num(defaults.u_min_lo) + ", " + num(defaults.u_min_hi) + "] sigma",
      "counts at and above u_min (overflow included)",
      "Kolmogorov-Smirnov distance of the fitted power law",
      "rate of the exponential exp(-lambda |u| / sigma) fitted above u_min",
      "b of the stretched exponential exp(-b (|u| / sigma)^1.5) fitted above u_min",
      "log-likelihood ratio power law - exponential (> 0: the power law fits better)",
      "two-sided Vuong p-value of the sign of lr_exponential",
      "log-likelihood ratio power law - stretched exponential",
      "two-sided Vuong p-value of the sign of lr_stretched"};
  for (int i = 0; i < kFields; ++i)
    out.push_back(
        make(side + "/" + names[i], {nbins}, std::move(v[i]), "1", what[i] + "; " + tail));
  out.push_back(make(side + "/alpha_umin", {nbins, ng}, std::move(au), "1",
                     "maximum-likelihood alpha above each u_min of tails/mle_umin (NaN: "
                     "fewer than tail_min_count counts); " +
                         tail));
  out.push_back(make(side + "/alpha_umin_err", {nbins, ng}, std::move(au_err), "1",
                     "Fisher error of " + side + "/alpha_umin"));
}

// Distances of each bin's u / sigma from the unit Gaussian, and the excess kurtosis.
void ChannelStatistics::add_gaussianity(std::vector<Observable>& out) const {
  const int bins = cfg_.bins;
  const std::size_t nbins = bins;
  const int hb = cfg_.u_hist_bins;
  for (const auto* comp : {"x", "y"}) {
    const auto& hist = comp[0] == 'x' ? hist_ux_ : hist_uy_;
    std::vector<double> l1(nbins), noise(nbins), kl(nbins), ek(nbins), ek_err(nbins),
        ek_bound(nbins), ek_ineff(nbins);
    for (int b = 0; b < bins; ++b) {
      const double* hh = hist.data() + std::size_t(b) * (hb + 2);
      const GaussianDistance d = gaussian_distance(hh + 1, hb, cfg_.u_hist_max, hh[0], hh[hb + 1]);
      l1[b] = d.l1;
      noise[b] = d.l1_noise;
      kl[b] = d.kl;
      const auto f = comp[0] == 'x' ? &BinEstimate::exkurt_x : &BinEstimate::exkurt_y;
      ek[b] = bin_estimate(series_.totals(), b).*f;
      const BlockError e = series_.blocking([&](const double* s) { return bin_estimate(s, b).*f; });
      ek_err[b] = e.error;
      ek_bound[b] = e.lower_bound;
      ek_ineff[b] = e.inefficiency;
    }
    const std::string c = comp;
    out.push_back(make("gaussianity/l1_" + c, {nbins}, std::move(l1), "1",
                       "sum |f_k - pi_k| of the u_" + c +
                           "/sigma histogram against N(0,1) bin probabilities, in [0, 2]"));
    out.push_back(make(
        "gaussianity/l1_noise_" + c, {nbins}, std::move(noise), "1",
        "expected gaussianity/l1_" + c + " for the same number of independent Gaussian draws"));
    out.push_back(make("gaussianity/kl_" + c, {nbins}, std::move(kl), "1",
                       "Kullback-Leibler divergence of the histogram from N(0,1), nats"));
    out.push_back(make("gaussianity/excess_kurtosis_" + c, {nbins}, std::move(ek), "1",
                       "kurtosis - 3 of u_" + c));
    out.push_back(
        make("gaussianity/excess_kurtosis_" + c + "_err", {nbins}, std::move(ek_err), "1",
             "standard error of gaussianity/excess_kurtosis_" + c + " from a blocking analysis"));
    out.push_back(make("gaussianity/excess_kurtosis_" + c + "_err_lower_bound", {nbins},
                       std::move(ek_bound), "1", kLowerBoundText));
    out.push_back(make("gaussianity/excess_kurtosis_" + c + "_err_inefficiency", {nbins},
                       std::move(ek_ineff), "1", kInefficiencyText));
  }
}

// g(dx) and the velocity correlations of pairs within a bin.
void ChannelStatistics::add_correlations(std::vector<Observable>& out) const {
  const int bins = cfg_.bins;
  const std::size_t nbins = bins;
  const double L = engine_.length;
  const UnitNames u = unit_names(engine_.gravity > 0);
  const std::string fl = fluctuation_note();
  const std::size_t nd = n_dx_;
  std::vector<double> dx(nd);
  for (std::size_t k = 0; k < nd; ++k) dx[k] = (k + 0.5) * cfg_.pair_resolution;
  std::vector<double> g(nbins * nd, kNaN), gerr(nbins * nd, kNaN), cxx(nbins * nd, kNaN),
      cyy(nbins * nd, kNaN), cxy(nbins * nd, kNaN);
  for (int b = 0; b < bins; ++b) {
    const BinEstimate e = bin_estimate(series_.totals(), b);
    // Ideal-gas count per dx bin at the bin's mean density: samples <N_b>^2 ddx / L, over the
    // pair samples.
    const double visits = pair_visits_[b];
    const double samples = double(pair_samples_);
    const double norm = samples > 0 ? visits * visits / samples * cfg_.pair_resolution / L : 0;
    for (std::size_t k = 0; k < nd; ++k) {
      const double* p = pairs_.data() + (std::size_t(b) * nd + k) * kPairChannels;
      const double n = p[kPairCount];
      if (norm > 0) {
        g[b * nd + k] = n / norm;
        gerr[b * nd + k] = std::sqrt(n) / norm;
      }
      if (n <= 0) continue;
      const double mx = e.mean_ux, my = e.mean_uy;
      cxx[b * nd + k] = (p[kPxx] - mx * p[kPx] + n * mx * mx) / n / e.Txx;
      cyy[b * nd + k] = (p[kPyy] - my * p[kPy] + n * my * my) / n / e.Tyy;
      cxy[b * nd + k] = (p[kPxy] - 0.5 * (my * p[kPx] + mx * p[kPy]) + n * mx * my) / n / e.Txx;
    }
  }
  out.push_back(make("pair_correlation/dx", {nd}, dx, u.length, "centres of the |dx| bins"));
  out.push_back(
      make("pair_correlation/g", {nbins, nd}, std::move(g), "1",
           "g(dx) of pairs with both centres in the bin, |dx| along x (minimum "
           "image); count L samples / (ddx (sum_samples N_b)^2) over the pair samples: pair "
           "density over the mean density squared, ideal gas = 1 - 1/N"));
  out.push_back(make("pair_correlation/g_err", {nbins, nd}, std::move(gerr), "1",
                     "counting (Poisson) error of pair_correlation/g"));
  out.push_back(
      make("velocity_correlation/dx", {nd}, std::move(dx), u.length, "centres of the |dx| bins"));
  const std::string vc = " over the pairs of pair_correlation/g, central" + fl;
  out.push_back(make("velocity_correlation/Cxx", {nbins, nd}, std::move(cxx), "1",
                     "<u_x(i) u_x(j)> / <u_x^2>" + vc));
  out.push_back(make("velocity_correlation/Cyy", {nbins, nd}, std::move(cyy), "1",
                     "<u_y(i) u_y(j)> / <u_y^2>" + vc));
  out.push_back(make("velocity_correlation/Cxy", {nbins, nd}, std::move(cxy), "1",
                     "<(u_x(i) u_y(j) + u_y(i) u_x(j)) / 2> / <u_x^2>" + vc));
}

// Whole-system values and balances, each with its blocking error.
void ChannelStatistics::add_system(std::vector<Observable>& out) const {
  const int bins = cfg_.bins;
  const double L = engine_.length, W = engine_.width;
  const double N = engine_.particles, g_acc = engine_.gravity;
  const UnitNames u = unit_names(engine_.gravity > 0);
  const double nu = N * kPi / (4 * L * W);
  const double g0 = henderson_g0(nu);
  const double lf = kPi / (8 * std::numbers::sqrt2 * nu);
  out.push_back(scalar("Kn", lf / g0 / W, "1",
                       "l_f / W, l_f = pi d / (8 sqrt2 nu g0), Henderson g0, nu = N pi/(4 L W)"));
  out.push_back(scalar("Kn_dilute", lf / W, "1", "Kn with g0 = 1"));

  const auto system_value = [&](auto&& f, const std::string& path, const std::string& unit,
                                const std::string& what, bool with_err) {
    out.push_back(scalar(path, f(series_.totals()), unit, what));
    if (!with_err) return;
    const BlockError e = series_.blocking(f);
    out.push_back(scalar(path + "_err", e.error, unit,
                         "standard error of " + path + " from a blocking analysis"));
    out.push_back(scalar(path + "_err_lower_bound", e.lower_bound, "1", kLowerBoundText));
    out.push_back(scalar(path + "_err_inefficiency", e.inefficiency, "1", kInefficiencyText));
  };
  const auto gl = [this](const double* s, int ch) { return s[global(ch)]; };
  const auto per_time = [&](const double* s, int ch) {
    const double d = gl(s, kDuration);
    return d > 0 ? gl(s, ch) / d : kNaN;
  };
  system_value(
      [&](const double* s) { return per_time(s, kPairs) * 2 / N + per_time(s, kWalls) / N; },
      "collision_rate", u.rate, "collisions per particle per unit time, (2 pairs + walls) / N t_s",
      true);
  system_value(
      [&](const double* s) {
        const double all = gl(s, kPairs) + gl(s, kWalls);
        return all > 0 ? gl(s, kTc) / all : kNaN;
      },
      "mean_tc_fraction", "1", "collisions made elastic by the TC rule / all collisions", true);
  system_value(
      [&](const double* s) {
        double t2 = 0, n = 0;
        for (int b = 0; b < bins; ++b) {
          const double* c = s + std::size_t(b) * kBinChannels;
          if (!(c[kN] > 0)) continue;
          t2 += c[kCxx] - c[kCx] * c[kCx] / c[kN] + c[kCyy] - c[kCy] * c[kCy] / c[kN];
          n += c[kN];
        }
        const double T = t2 / (2 * n), Nmean = n / gl(s, kSamples);
        return 1 + per_time(s, kVirial) / (2 * Nmean * T);
      },
      "pressure_Z", "1",
      "P A / (N T), P A = N T + sum r.dp / (2 t_s), T bin-wise about the time-averaged U_x(y)",
      true);
  system_value([&](const double* s) { return per_time(s, kPairLoss) + per_time(s, kWallLoss); },
               "dissipation_rate", u.power, "pair + wall energy loss per time", true);
  system_value([&](const double* s) { return gl(s, kQ) / gl(s, kSamples); }, "mean_flow_rate",
               u.velocity, "time average of the mean c_x of a snapshot", true);
  system_value(
      [&](const double* s) {
        return g_acc > 0 ? -(per_time(s, kLowDpx) + per_time(s, kHighDpx)) / (N * g_acc) : kNaN;
      },
      "momentum_balance", "1",
      "x-momentum taken by the walls per unit time / (N m g); 1 in steady state", true);
  system_value(
      [&](const double* s) {
        const double loss = per_time(s, kPairLoss) + per_time(s, kWallLoss);
        return g_acc > 0 ? N * g_acc * gl(s, kQ) / gl(s, kSamples) / loss : kNaN;
      },
      "energy_balance", "1", "N m g <c_x> / (pair + wall loss rate); 1 in steady state", true);
  const std::string per_length = " per unit time per unit length L";
  system_value(
      [&](const double* s) { return per_time(s, kLowDpy) / L; }, "wall_low/normal_stress", u.stress,
      "normal force per length the disks exert on the wall at y = 0 (y-impulse" + per_length + ")",
      true);
  system_value([&](const double* s) { return -per_time(s, kLowDpx) / L; }, "wall_low/shear_stress",
               u.stress,
               "x-force per length the disks exert on the wall at y = 0 (-x-impulse to disks" +
                   per_length + ")",
               true);
  system_value([&](const double* s) { return -per_time(s, kHighDpy) / L; },
               "wall_high/normal_stress", u.stress,
               "normal force per length the disks exert on the wall at y = W", true);
  system_value([&](const double* s) { return -per_time(s, kHighDpx) / L; },
               "wall_high/shear_stress", u.stress,
               "x-force per length the disks exert on the wall at y = W", true);
}

// What the sampling was: its length, blocks and modes.
void ChannelStatistics::add_sampling(std::vector<Observable>& out) const {
  const UnitNames u = unit_names(engine_.gravity > 0);
  const std::string mode(name_of(cfg_.mean));
  out.push_back(scalar("sampling/samples", double(series_.samples()), "1", "sample units used"));
  out.push_back(scalar("sampling/time", sampling_time(), u.time, "length of the sampling window"));
  out.push_back(scalar("sampling/blocks", series_.complete_blocks(), "1",
                       "complete stored blocks, the finest level of the blocking analysis"));
  out.push_back(scalar("sampling/samples_per_block", double(series_.samples_per_block()), "1",
                       "samples per stored block"));
  out.push_back(scalar("sampling/pair_every", double(pair_every_), "1",
                       "pair and velocity correlations at every pair_every-th sample"));
  out.push_back(scalar("sampling/pair_samples", double(pair_samples_), "1",
                       "samples behind pair_correlation and velocity_correlation"));
  out.push_back(scalar("sampling/fluctuation_mean", double(int(cfg_.mean)), "1",
                       "mean removed from c_x: 0 bin_instantaneous, 1 bin_time_averaged, 2 "
                       "channel_instantaneous; used: " +
                           mode));
}

void ChannelStatistics::save(std::ostream& out) const {
  ArchiveWriter w(out);
  w.tag(kMagic);
  w.put(std::uint64_t(kVersion));
  // The configuration, so that load() can refuse a mismatch.
  w.put(std::uint64_t(std::uint64_t(cfg_.bins)));
  w.put(std::uint64_t(std::uint64_t(cfg_.mean)));
  w.put(std::uint64_t(std::uint64_t(cfg_.u_hist_bins)));
  w.put(std::uint64_t(std::uint64_t(cfg_.cx_hist_bins)));
  w.put(std::uint64_t(std::uint64_t(n_dx_)));
  w.put(std::uint64_t(std::uint64_t(cfg_.blocks)));
  w.put(double(cfg_.u_hist_max));
  w.put(double(pair_range_));
  w.put(double(engine_.length));
  w.put(double(engine_.width));
  w.put(std::uint64_t(pair_every_));
  // State.
  w.put(std::uint64_t(started_));
  w.put(double(t_last_));
  w.put(double(t_begin_));
  series_.save(out);
  w.put(ref_x_);
  w.put(ref_set_);
  w.put(hist_ux_);
  w.put(hist_uy_);
  w.put(hist_cx_);
  w.put(std::uint64_t(cx_range_set_));
  w.put(double(cx_lo_));
  w.put(double(cx_hi_));
  w.put(pairs_);
  w.put(std::uint64_t(pair_samples_));
  w.put(pair_visits_);
  if (!out) throw std::runtime_error("statistics checkpoint: write failed");
}

void ChannelStatistics::load(std::istream& in) {
  ArchiveReader r(in);
  r.expect(kMagic);
  if (const auto v = r.value<std::uint64_t>(); v != kVersion)
    throw std::runtime_error("statistics checkpoint: format version " + std::to_string(v) +
                             ", this gpf reads version " + std::to_string(kVersion) +
                             " only (docs/file-format.md#format-versions); start the run afresh");
  const bool same = r.value<std::uint64_t>() == std::uint64_t(cfg_.bins) &&
                    r.value<std::uint64_t>() == std::uint64_t(cfg_.mean) &&
                    r.value<std::uint64_t>() == std::uint64_t(cfg_.u_hist_bins) &&
                    r.value<std::uint64_t>() == std::uint64_t(cfg_.cx_hist_bins) &&
                    r.value<std::uint64_t>() == std::uint64_t(n_dx_) &&
                    r.value<std::uint64_t>() == std::uint64_t(cfg_.blocks) &&
                    r.value<double>() == cfg_.u_hist_max && r.value<double>() == pair_range_ &&
                    r.value<double>() == engine_.length && r.value<double>() == engine_.width &&
                    r.value<std::uint64_t>() == std::uint64_t(pair_every_);
  if (!same) throw std::runtime_error("statistics checkpoint: made with another configuration");
  started_ = r.value<std::uint64_t>() != 0;
  t_last_ = r.value<double>();
  t_begin_ = r.value<double>();
  series_.load(in);
  ref_x_ = r.value<std::vector<double>>();
  ref_set_ = r.value<std::vector<double>>();
  hist_ux_ = r.value<std::vector<double>>();
  hist_uy_ = r.value<std::vector<double>>();
  hist_cx_ = r.value<std::vector<double>>();
  cx_range_set_ = r.value<std::uint64_t>() != 0;
  cx_lo_ = r.value<double>();
  cx_hi_ = r.value<double>();
  pairs_ = r.value<std::vector<double>>();
  pair_samples_ = r.value<std::uint64_t>();
  pair_visits_ = r.value<std::vector<double>>();
  if (ref_x_.size() != std::size_t(cfg_.bins) || pair_visits_.size() != std::size_t(cfg_.bins) ||
      pairs_.size() != std::size_t(cfg_.bins) * n_dx_ * kPairChannels ||
      series_.width() != std::size_t(cfg_.bins) * kBinChannels + kGlobalChannels)
    throw std::runtime_error("statistics checkpoint: inconsistent array sizes");
}

}  // namespace gpf
