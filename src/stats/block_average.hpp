#pragma once
// Block averaging for time series of unknown length, with a blocking analysis of every error.
//
// Every "sample unit" (one snapshot plus the collisions since the previous one) adds a vector of
// sums; consecutive units are grouped into stored blocks of equal length. The block length
// doubles whenever 2 S blocks are complete (adjacent pairs merged), so that at any time there are
// between S and 2 S - 1 of them (S = kBlockingLevels-fold the requested minimum B; fewer only
// while there are fewer samples). Deterministic, needs no knowledge of the run length, and its
// state is a few flat arrays, so checkpoints are exact.
//
// The error of an estimate q(sums) at one block length is the standard error from the spread of
// the block estimates, sqrt(sum_b (q_b - mean q_b)^2 / (n_b (n_b - 1))). Correlated samples make
// it grow with the block length until the blocks are longer than the correlations; there it
// levels off (Flyvbjerg & Petersen, J. Chem. Phys. 91, 461, 1989). blocking() reads it at the
// stored blocks and at 2, 4, 8, ... of them merged, as long as at least B blocks remain (levels
// l = 0 .. L), each with its own uncertainty d_l = e_l / sqrt(2 (n_l - 1)). The plateau starts at
// the first level l <= L - 2 from which no longer blocks give a larger error beyond the noise of
// the longer level: e_m - e_l <= d_m for every m > l (one-sided and strict, so that a steady rise
// over the levels is not taken for noise). There the error is e_l. With no plateau
// (still growing at the longest blocks, or fewer than three levels) the error is e_L and marked
// as a lower bound. The unit-in-progress block (incomplete) counts in totals but not in errors.
//
// Statistical inefficiency: s = p_0 (e / e_0)^2, p_0 the stored blocks' length in samples and e_0
// their error, e the error read: how many consecutive samples count as one independent one
// (e^2 = s sigma^2 / N). Exact when the samples are correlated over more than p_0; when they are
// not, the stored blocks are already independent and s comes out near p_0, an upper bound.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <istream>
#include <limits>
#include <ostream>
#include <vector>

#include "engine/archive.hpp"

namespace gpf {

// Stored blocks per requested block: the longest blocks in an error are 2^4 stored ones, so a
// plateau can be seen over a factor 16 in block length.
inline constexpr int kBlockingLevels = 16;

struct BlockError {
  double error = std::numeric_limits<double>::quiet_NaN();
  bool lower_bound = true;          // no plateau: the true error is likely larger
  std::uint64_t block_samples = 0;  // samples per block where the error was read
  double inefficiency = std::numeric_limits<double>::quiet_NaN();  // s, see the top of this file
};

class BlockSeries {
 public:
  BlockSeries() = default;
  BlockSeries(std::size_t width, int min_blocks)
      : width_(width),
        min_blocks_(min_blocks < 2 ? 2 : min_blocks),
        stored_blocks_(kBlockingLevels * min_blocks_),
        current_(width, 0.0),
        partial_(width, 0.0),
        totals_(width, 0.0) {}

  std::size_t width() const { return width_; }
  // Sums of the sample unit in progress; add into it, then call end_sample().
  double* current() { return current_.data(); }
  const double* current() const { return current_.data(); }

  void end_sample() {
    for (std::size_t k = 0; k < width_; ++k) {
      totals_[k] += current_[k];
      partial_[k] += current_[k];
      current_[k] = 0.0;
    }
    ++samples_;
    if (++in_partial_ < per_block_) return;
    blocks_.insert(blocks_.end(), partial_.begin(), partial_.end());
    std::fill(partial_.begin(), partial_.end(), 0.0);
    in_partial_ = 0;
    if (complete_blocks() < 2 * stored_blocks_) return;
    // Merge adjacent pairs: 2 S blocks of length p become S blocks of length 2 p.
    for (int b = 0; b < stored_blocks_; ++b)
      for (std::size_t k = 0; k < width_; ++k)
        blocks_[b * width_ + k] = blocks_[2 * b * width_ + k] + blocks_[(2 * b + 1) * width_ + k];
    blocks_.resize(stored_blocks_ * width_);
    per_block_ *= 2;
  }

  // Sums over every completed sample unit.
  const double* totals() const { return totals_.data(); }
  std::uint64_t samples() const { return samples_; }
  int complete_blocks() const { return width_ ? int(blocks_.size() / width_) : 0; }
  const double* block(int b) const { return blocks_.data() + std::size_t(b) * width_; }
  std::uint64_t samples_per_block() const { return per_block_; }

  // The blocking analysis of q (see the top of this file). Blocks where q is not finite (e.g. an
  // empty bin) are skipped; NaN with fewer than two usable blocks at every level.
  template <class F>
  BlockError blocking(F&& q) const {
    const std::vector<std::vector<double>>& levels = merged_levels();
    std::vector<double> e, d;
    std::vector<std::uint64_t> length;
    for (std::size_t l = 0; l < levels.size(); ++l) {
      const std::vector<double>& blocks = levels[l];
      const std::size_t n = width_ ? blocks.size() / width_ : 0;
      double sum = 0;
      std::vector<double> v;
      v.reserve(n);
      for (std::size_t b = 0; b < n; ++b) {
        const double x = q(blocks.data() + b * width_);
        if (!std::isfinite(x)) continue;
        v.push_back(x);
        sum += x;
      }
      if (v.size() < 2) break;
      const double mean = sum / double(v.size());
      double sum2 = 0;
      for (double x : v) sum2 += (x - mean) * (x - mean);
      const double nv = double(v.size());
      e.push_back(std::sqrt(sum2 / (nv * (nv - 1))));
      d.push_back(e.back() / std::sqrt(2 * (nv - 1)));
      length.push_back(per_block_ << l);
    }
    BlockError r;
    if (e.empty()) return r;
    const std::size_t last = e.size() - 1;
    // A plateau needs two longer levels that agree with it: one alone is too noisy (it has the
    // fewest blocks) to tell a rise of a third from scatter.
    const auto read = [&](std::size_t l, bool bound) {
      const double s = e[0] > 0 ? double(length[0]) * (e[l] / e[0]) * (e[l] / e[0])
                                : std::numeric_limits<double>::quiet_NaN();
      return BlockError{e[l], bound, length[l], s};
    };
    for (std::size_t l = 0; l + 2 <= last; ++l) {
      bool flat = true;
      for (std::size_t m = l + 1; m <= last && flat; ++m) flat = e[m] - e[l] <= d[m];
      if (flat) return read(l, false);
    }
    return read(last, true);
  }

  // The complete blocks, then 2, 4, ... of them merged while at least B remain (level 0 always).
  // Kept until the next sample, so that the errors of many estimates merge the blocks once.
  const std::vector<std::vector<double>>& merged_levels() const {
    if (levels_samples_ == samples_ && !levels_.empty()) return levels_;
    levels_.assign(1, blocks_);
    for (int n = complete_blocks() / 2; n >= min_blocks_; n /= 2) {
      const std::vector<double>& finer = levels_.back();
      std::vector<double> coarser(std::size_t(n) * width_);
      for (int b = 0; b < n; ++b)
        for (std::size_t k = 0; k < width_; ++k)
          coarser[b * width_ + k] = finer[2 * b * width_ + k] + finer[(2 * b + 1) * width_ + k];
      levels_.push_back(std::move(coarser));
    }
    levels_samples_ = samples_;
    return levels_;
  }

  void save(std::ostream& out) const {
    ArchiveWriter w(out);
    w.put(std::uint64_t(width_));
    w.put(std::uint64_t(std::uint64_t(min_blocks_)));
    w.put(std::uint64_t(std::uint64_t(stored_blocks_)));
    w.put(std::uint64_t(per_block_));
    w.put(std::uint64_t(in_partial_));
    w.put(std::uint64_t(samples_));
    w.put(current_);
    w.put(partial_);
    w.put(totals_);
    w.put(blocks_);
  }
  void load(std::istream& in) {
    ArchiveReader r(in);
    width_ = r.value<std::uint64_t>();
    min_blocks_ = int(r.value<std::uint64_t>());
    stored_blocks_ = int(r.value<std::uint64_t>());
    per_block_ = r.value<std::uint64_t>();
    in_partial_ = r.value<std::uint64_t>();
    samples_ = r.value<std::uint64_t>();
    current_ = r.value<std::vector<double>>();
    partial_ = r.value<std::vector<double>>();
    totals_ = r.value<std::vector<double>>();
    blocks_ = r.value<std::vector<double>>();
    levels_.clear();
  }

 private:
  std::size_t width_ = 0;
  int min_blocks_ = 20;
  int stored_blocks_ = kBlockingLevels * 20;
  std::uint64_t per_block_ = 1, in_partial_ = 0, samples_ = 0;
  std::vector<double> current_, partial_, totals_, blocks_;
  mutable std::vector<std::vector<double>> levels_;  // merged_levels() of samples_ samples
  mutable std::uint64_t levels_samples_ = 0;
};

}  // namespace gpf
