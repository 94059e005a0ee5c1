#pragma once
// Bin-wise statistics of the channel (docs/model.md#observables): profiles, velocity
// distributions and their tails, pair and velocity correlations, stresses, and the whole-system
// balances, each with a block-average error. Fed by snapshots at fixed time intervals and by
// every collision in between.
//
// Sampling window. begin(t) opens it (if never called, the first sample() only opens it and is
// not used). Sample unit k = the snapshot at t_k plus the collisions in (t_{k-1}, t_k]; block
// errors group consecutive units (stats/block_average.hpp). Collisions before the window opens
// are ignored, so the observer may be attached early.
//
// Definitions (engine units m = d = 1; bins k = 0..bins-1 cover [k h, (k+1) h) of the centre y,
// h = W / bins; averages <.> run over all disk visits of the bin in all samples):
// - Fluctuations. u_x = c_x - M_x with M_x by `FluctuationMean`:
//     bin_instantaneous: the paper's U_x(t), the mean of the disks in the bin at that sample.
//       Exact to the paper, but biased: <u_x^2> = sigma^2 (1 - 1/N_bin), and pairs in the same
//       bin at the same time have sum u = 0, so C_xx has an offset of about -1 / (N_bin - 1).
//     bin_time_averaged: U_x(y), the time average of the bin. Computed exactly (two-pass
//       equivalent): all power sums are taken about a fixed per-bin reference (the bin mean at
//       its first non-empty sample) and re-centred at the end; only the histograms use the
//       running mean (below).
//     channel_instantaneous: the mean c_x of the whole channel at that sample.
//   u_y = c_y (paper). Moments (T, skewness, kurtosis, kinetic stress) and correlations are
//   central: about the final time average of u in the bin, which is 0 in bin_instantaneous.
// - nu = <N_bin> pi / 4 / (L h); U_x, U_y = <c>; T = (Txx + Tyy) / 2, Txx = <u_x^2>, ...;
//   skew = m3 / m2^1.5, kurt = m4 / m2^2 (3 for a Gaussian).
// - Stress (pressure-tensor sign, positive = compressive; force per length):
//   kinetic P_ab = n <u_a u_b>, n = <N_bin> / (L h);
//   collisional P_ab = sum_pair-collisions f_k r_a dp_b / (L h t_s), r = r_i - r_j at contact,
//   dp the impulse on i, f_k the fraction of the segment r_j -> r_i lying in bin k (along y).
//   The segment rule is the Irving-Kirkwood one: the momentum a collision carries across a line
//   y = const counts wherever the segment crosses it, so P_yx(y), P_yy(y) obey the local
//   momentum balance exactly; splitting half to each partner's bin would smear it over d / 2.
// - Histograms of x = (u - mu) / sigma per bin, mu and sigma = the bin's running mean and std of
//   u including the current sample (sigma is only known at the end; after a few samples the
//   running values are within 1/sqrt(samples) of the final ones, so the early mis-scaling is
//   negligible in a long run). Stored as the normalised density (integral over all x = 1, the
//   under/overflow fraction outside the range) and its value P(0) at the centre bin, so plots
//   can show P / P(0).
// - c_x histogram per bin: raw c_x; range from StatsConfig or, if unset, fixed at the first
//   sample to mean +- 2.5 x (max |c_x - mean|) over the channel (deterministic, identical for all
//   later samples, so resumed and merged runs agree). Under/overflow fraction reported.
// - Tails: stats/tail_fit.hpp on the u/sigma counts; Gaussianity: excess kurtosis, and the L1
//   distance and KL divergence of the histogram from N(0, 1) with its noise level.
// - Pair samples: g and C below are taken at every pair_every-th sample only (the first, the
//   (K+1)-th, ...), because counting every pair within R costs more than everything else a
//   sample does in a dense channel; their averages run over those samples, with their own counts
//   of samples and disk visits. The automatic K (pair_every = 0) keeps the pairs counted per disk
//   and sample near kPairPartners: K = max(1, round((N / bins) (R / L) / kPairPartners)), where
//   (N / bins) (R / L) is a disk's expected partners within R ahead in its bin.
// - g(dx) per bin, pairs with both centres in the bin, dx = |minimum image x_i - x_j| < R:
//   the pair density over the square of the bin's mean density. With n = <N_b> / (L h), a
//   dx-bin of width r holds on average n^2 (L h)^2 g r / L pairs per sample (|dx| of a pair is
//   uniform on [0, L/2] without correlations), so g = count L / (r samples <N_b>^2), samples and
//   <N_b> those of the pair samples. An ideal gas
//   of N disks in the whole box gives 1 - 1/N (binomial N_b). Normalising by each sample's own
//   N_b (N_b - 1) instead would impose the canonical sum rule on the few disks of a bin and lift
//   g by ~(1 - S(0)) / N_b: 5 % for 0.25 d strips at nu = 0.4, 2 % for the paper's bins.
//   Strip geometry: g(dx) averages the 2D g(r) over r in [dx, sqrt(dx^2 + h^2)] (triangular
//   weight in the y-offset), so it is non-zero down to dx = sqrt(1 - h^2) and its contact value
//   is below g(1+) by ~g' h^2 / 12; compare with theory only for h << 1 (see the tests).
// - C_ab(dx) = <u_a(i) u_b(j)> / <u_a u_a> over the same pairs (central: about the bin's time
//   average of u; that average and <u_a u_a> are the bin's, over all samples). C_xy is symmetrised
//   over the order of the pair, (u_x,i u_y,j + u_y,i u_x,j)/2, because only |dx| is binned.
// - Kn = l_f / W, l_f = pi d / (8 sqrt2 nu g0), g0 Henderson or 1 (dilute); nu = N pi/(4 L W).
// - collision_rate = (2 pairs + walls) / N / t_s; tc_fraction = TC-elastic / all collisions.
// - pressure_Z = P A / (N T), P A = N T + sum_pairs r . dp / (2 t_s), T the bin-wise granular
//   temperature about the time-averaged profile U_x(y) (independent of the mode and bin count).
// - Walls: normal stress = force per length the disks exert on the wall (positive, pushing it
//   outward), shear stress = x-force per length on the wall, from the impulses per L t_s.
// - momentum_balance = -(sum wall dp_x) / t_s / (N m g); energy_balance = N m g <Q> /
//   (pair + wall loss rate), Q the mean c_x of a sample. Both 1 in steady state; NaN if g = 0.
#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "common/units.hpp"
#include "engine/config.hpp"
#include "engine/snapshot.hpp"
#include "stats/block_average.hpp"
#include "stats/observable.hpp"
#include "stats/stats_config.hpp"

namespace gpf {

class RunSummary;

class ChannelStatistics : public CollisionObserver {
 public:
  // Throws std::invalid_argument on a configuration that cannot work (bins < 1, ...).
  ChannelStatistics(const StatsConfig& stats, const EngineConfig& engine);

  void begin(double time);
  void sample(const Snapshot& s);
  void on_collision(const CollisionRecord& c) override;
  // Also passes every collision to summary (null: to none), in place of a fan-out observer
  // that would cost two more virtual calls per collision. Not part of the saved state.
  void forward_collisions(RunSummary* summary) { summary_ = summary; }
  std::vector<Observable> results() const;

  // Full accumulator state, versioned binary; load() requires the same configuration (throws
  // std::runtime_error otherwise). save -> load -> continue is bit-identical to not stopping.
  void save(std::ostream& out) const;
  void load(std::istream& in);

  const StatsConfig& config() const { return cfg_; }
  bool started() const { return started_; }
  std::uint64_t samples() const { return series_.samples(); }
  double sampling_time() const;
  int pair_bins() const { return n_dx_; }
  int pair_every() const { return pair_every_; }  // as used: the automatic value resolved
  std::uint64_t pair_samples() const { return pair_samples_; }
  // A disk's partners per pair sample aimed at by the automatic pair_every.
  static constexpr double kPairPartners = 2;

 private:
  // Per-bin sums of one sample unit, laid out [bin][channel] in the block series.
  enum BinChannel {
    kN,  // disk visits
    kCx,
    kCy,  // sum (c_x - ref_x), sum c_y: U and the mode-free temperature
    kCxx,
    kCyy,  // sum (c_x - ref_x)^2, sum c_y^2
    kUx,
    kUy,  // power sums of the mode's u
    kUxx,
    kUyy,
    kUxy,
    kUxxx,
    kUyyy,
    kUxxxx,
    kUyyyy,
    kVxx,
    kVxy,
    kVyx,
    kVyy,   // collisional virial f r_a dp_b
    kColl,  // pair collisions of disks in the bin (each collision counts once per disk)
    kBinChannels
  };
  // Whole-system sums of one sample unit, after the bins.
  enum GlobalChannel {
    kSamples,
    kDuration,
    kQ,  // kQ: mean c_x of the snapshot
    kPairs,
    kWalls,
    kTc,
    kPairLoss,
    kWallLoss,
    kLowDpx,
    kLowDpy,
    kHighDpx,
    kHighDpy,
    kVirial,  // sum r . dp over pair collisions
    kGlobalChannels
  };
  // Pair-correlation sums per (bin, dx bin).
  // fill_pairs adds (count, xx), (yy, xy) and (x, y) as pairs of neighbours.
  enum PairChannel { kPairCount, kPxx, kPyy, kPxy, kPx, kPy, kPairChannels };

  int bin_of(double y) const;
  int bin_of_row(int k) const;  // the bin of the row of height h numbered k
  std::size_t global(int ch) const { return std::size_t(cfg_.bins) * kBinChannels + ch; }
  void add_virial(const CollisionRecord& c);
  void fill_pairs(const Snapshot& s, int bin, const int* members, int count);

  // results(), group by group.
  struct BinEstimate;
  BinEstimate bin_estimate(const double* sums, int b) const;
  std::string fluctuation_note() const;  // how u is taken, for the descriptions
  void add_profiles(std::vector<Observable>& out) const;
  void add_velocity_distributions(std::vector<Observable>& out) const;
  void add_tail_fits(std::vector<Observable>& out) const;
  void add_tail_mle(std::vector<Observable>& out) const;
  void add_tail_mle_side(std::vector<Observable>& out, const std::vector<double>& hist,
                         const std::string& comp, int sign, const std::vector<double>& side_edges,
                         const std::vector<double>& grid) const;
  void add_gaussianity(std::vector<Observable>& out) const;
  void add_correlations(std::vector<Observable>& out) const;
  void add_system(std::vector<Observable>& out) const;
  void add_sampling(std::vector<Observable>& out) const;

  StatsConfig cfg_;
  EngineConfig engine_;
  bool periodic_y_ = false;
  double bin_h_ = 1;
  int n_dx_ = 0;
  double pair_range_ = 0;
  int pair_every_ = 1;

  bool started_ = false;
  double t_last_ = 0, t_begin_ = 0;
  BlockSeries series_;
  std::vector<double> ref_x_, ref_set_;    // per bin
  std::vector<double> hist_ux_, hist_uy_;  // [bin][u_hist_bins + 2]: under, bins..., over
  std::vector<double> hist_cx_;            // [bin][cx_hist_bins + 2]
  double cx_lo_ = 0, cx_hi_ = 0;
  bool cx_range_set_ = false;
  std::vector<double> pairs_;  // [bin][dx][kPairChannels]
  std::uint64_t pair_samples_ = 0;
  std::vector<double> pair_visits_;  // [bin]: disk visits in the pair samples
  RunSummary* summary_ = nullptr;

  // Scratch for sample(), not state.
  std::vector<int> bin_index_, order_, start_;
  struct XIndex {
    double x;
    int i;
  };
  std::vector<double> u_;  // [disk]: u_x, u_y of the current sample
  std::vector<int> cursor_;
  std::vector<XIndex> by_x_;
  std::vector<double> sorted_x_, sorted_u_;  // fill_pairs: by_x_ twice over, u as (u_x, u_y)
};

}  // namespace gpf
