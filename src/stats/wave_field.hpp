#pragma once
// The area fraction nu(x, t) and flux j(x, t) along the channel, sampled in columns of width dx
// and bands of the statistics' bins, for density waves: one row of columns per band and sample.
//
// Definitions (engine units d = m = 1): a disk belongs to a band if the bin of its centre,
// floor(y / h) with h = W / bins (clamped into [0, bins - 1], wrapped with periodic y), lies in
// the band's bin range [lo, hi] (1-based, inclusive). Each disk's area pi / 4 is split exactly
// among the columns it overlaps (circle segments), and
//   nu(column) = (area of the band's disks in the column) / (dx * band height),
//   j(column)  = sum over the same area shares of share * vx (lab frame) / (dx * band height),
// band height = (hi - lo + 1) h. So for band 0 (all bins) sum_columns nu dx W = N pi / 4 and
// sum_columns j dx W = (pi / 4) sum vx, to rounding. Columns are fixed in a frame moving at
// frame_velocity: a disk's column is that of x - frame_velocity (t - origin_time), wrapped into
// [0, L); 0 is the lab frame.
//
// Storage: every sample appends one row (time, sample index, nu and j of every band). Rows are
// kept up to settings.max_bytes(); beyond that the oldest are dropped (rows_dropped counts them).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <span>
#include <utility>
#include <vector>

#include "engine/snapshot.hpp"
#include "stats/stats_config.hpp"
#include "stats/wave_settings.hpp"

namespace gpf {

struct WaveFieldConfig {
  double length = 0, width = 0;  // channel L x W (d)
  bool periodic_y = false;
  int bins = StatsConfig{}.bins;  // the statistics' bins across the channel (StatsConfig::bins)
  WaveSettings settings;          // [waves]: column width, bands, the bound on the stored rows
  double every = 0;           // the sampling interval in use: settings.every, or the automatic one
  double frame_velocity = 0;  // columns fixed in a frame moving at this velocity
  double origin_time = 0;     // t0 of that frame
};

class WaveField {
 public:
  // Throws std::invalid_argument naming the first bad field of the configuration.
  explicit WaveField(const WaveFieldConfig& config);

  // Appends one row: disks in the lab frame at time t (x in [0, L), as Simulation::states_at
  // gives them; any order; x out of range stays memory-safe but is not wrapped exactly). Times
  // must not decrease (std::invalid_argument).
  void sample(double t, std::span<const DiskState> disks);

  // The columns a channel of this length holds for a requested width (dx = length / columns).
  static double column_count(double length, double column_width) {
    return std::max(1.0, std::nearbyint(length / column_width));
  }
  const WaveFieldConfig& config() const { return cfg_; }
  int columns() const { return columns_; }
  double dx() const { return dx_; }
  int bands() const { return static_cast<int>(band_lo_.size()); }
  std::pair<int, int> band_bins(int band) const;  // 1-based inclusive
  double band_height(int band) const;

  std::size_t rows() const { return rows_; }  // stored now
  std::size_t max_rows() const { return max_rows_; }
  std::uint64_t samples() const { return samples_; }  // taken so far, dropped ones included
  std::uint64_t rows_dropped() const { return samples_ - rows_; }

  // The stored rows, oldest first: nu and j as [rows][columns], the sample times, and each
  // row's sample index (0 for the first sample ever taken; it skips the dropped rows).
  std::vector<double> nu(int band) const;
  std::vector<double> j(int band) const;
  std::vector<double> times() const;
  std::vector<std::int64_t> sample_indices() const;

  // Full state, versioned binary; load() requires the same configuration (std::runtime_error
  // otherwise). save -> load -> continue gives the rows of an uninterrupted run.
  void save(std::ostream& out) const;
  void load(std::istream& in);

 private:
  std::size_t slot_of(std::size_t row) const {  // ring position of the row-th oldest row
    const std::size_t s = head_ + row;
    return s < rows_ ? s : s - rows_;
  }
  // Row layout: [band][nu, j][columns].
  std::size_t row_doubles() const { return band_lo_.size() * 2 * std::size_t(columns_); }
  std::vector<double> extract(int band, int quantity) const;
  int bin_of(double y) const;
  template <bool banded>
  void add_wide(std::span<const DiskState> disks, double shift);
  void add_narrow(std::span<const DiskState> disks, double shift);
  void split_narrow(double x, double vx, double* acc);  // a disk over several columns

  WaveFieldConfig cfg_;
  int columns_ = 1;
  double dx_ = 1, inv_dx_ = 1, bin_h_ = 1;
  std::vector<int> band_lo_, band_hi_;  // 0-based inclusive bins
  // Bins grouped where no band boundary separates them: each disk is added to its group once,
  // and a band sums its groups' columns afterwards.
  std::vector<int> group_of_bin_, band_first_group_, band_last_group_;
  int groups_ = 1;

  std::size_t max_rows_ = 0, rows_ = 0, head_ = 0;  // head_: slot of the oldest row
  std::uint64_t samples_ = 0;
  std::vector<double> data_;  // [slot][row_doubles()]
  std::vector<double> time_;  // [slot]
  std::vector<std::int64_t> index_;

  // Scratch of sample(), not state: [group][ghost, columns, ghost][area, flux], and what the
  // vector kernel computed for one block of disks.
  std::vector<double> acc_;
  static constexpr int kBlock = 256;
  std::vector<std::int32_t> own_, step_;
  std::vector<double> beyond_, farther_;
};

// The sampling interval of [waves] every = "auto" (docs/density-waves.md#sampling): in the frame
// moving at frame_velocity, band b's disks move at U_b +- sigma_b (mean and standard deviation
// of their c_x, bands by centre bin as in WaveField), so a pattern carried by them crosses a
// column of width dx in dx / (|U_b - V| + sigma_b). The interval is the shortest of these over
// the bands (band 0, the whole width, included): no band moves more than one column between two
// samples, so that no wavenumber up to the columns' Nyquist limit aliases. 0 if every disk is at
// rest in that frame (no interval follows from the flow).
double wave_sampling_interval(std::span<const double> y, std::span<const double> vx, double width,
                              int bins, const std::vector<BinBand>& bands, double dx,
                              double frame_velocity);

}  // namespace gpf
