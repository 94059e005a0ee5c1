#pragma once
// Block averaging for time series of unknown length: every "sample unit" (one snapshot plus the
// collisions since the previous one) adds a vector of sums; consecutive units are grouped into
// blocks. The block length doubles whenever 2 B blocks are complete (adjacent pairs merged), so
// that at any time there are between B and 2 B - 1 complete blocks of equal length (B = the
// requested count, fewer only while there are fewer than B samples). Deterministic, needs no
// knowledge of the run length, and its state is a few flat arrays, so checkpoints are exact.
//
// The error of an estimate q(sums) is the standard error from the spread of the block
// estimates, sqrt(sum_b (q_b - mean q_b)^2 / (n_b (n_b - 1))), i.e. the std of the block means
// over sqrt(n_b - 1). The unit-in-progress block (incomplete) counts in totals but not in errors.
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

class BlockSeries {
 public:
  BlockSeries() = default;
  BlockSeries(std::size_t width, int min_blocks)
      : width_(width),
        min_blocks_(min_blocks < 2 ? 2 : min_blocks),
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
    if (complete_blocks() < 2 * min_blocks_) return;
    // Merge adjacent pairs: 2 B blocks of length p become B blocks of length 2 p.
    for (int b = 0; b < min_blocks_; ++b)
      for (std::size_t k = 0; k < width_; ++k)
        blocks_[b * width_ + k] = blocks_[2 * b * width_ + k] + blocks_[(2 * b + 1) * width_ + k];
    blocks_.resize(min_blocks_ * width_);
    per_block_ *= 2;
  }

  // Sums over every completed sample unit.
  const double* totals() const { return totals_.data(); }
  std::uint64_t samples() const { return samples_; }
  int complete_blocks() const { return width_ ? int(blocks_.size() / width_) : 0; }
  const double* block(int b) const { return blocks_.data() + std::size_t(b) * width_; }
  std::uint64_t samples_per_block() const { return per_block_; }

  // Standard error of q from the complete blocks; blocks where q is not finite (e.g. an empty
  // bin) are skipped. NaN with fewer than two usable blocks.
  template <class F>
  double error(F&& q) const {
    double sum = 0, sum2 = 0;
    int n = 0;
    std::vector<double> v;
    v.reserve(complete_blocks());
    for (int b = 0; b < complete_blocks(); ++b) {
      const double x = q(block(b));
      if (!std::isfinite(x)) continue;
      v.push_back(x);
      sum += x;
      ++n;
    }
    if (n < 2) return std::numeric_limits<double>::quiet_NaN();
    const double mean = sum / n;
    for (double x : v) sum2 += (x - mean) * (x - mean);
    return std::sqrt(sum2 / (double(n) * (n - 1)));
  }

  void save(std::ostream& out) const {
    ArchiveWriter w(out);
    w.put(std::uint64_t(width_));
    w.put(std::uint64_t(std::uint64_t(min_blocks_)));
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
    per_block_ = r.value<std::uint64_t>();
    in_partial_ = r.value<std::uint64_t>();
    samples_ = r.value<std::uint64_t>();
    current_ = r.value<std::vector<double>>();
    partial_ = r.value<std::vector<double>>();
    totals_ = r.value<std::vector<double>>();
    blocks_ = r.value<std::vector<double>>();
  }

 private:
  std::size_t width_ = 0;
  int min_blocks_ = 20;
  std::uint64_t per_block_ = 1, in_partial_ = 0, samples_ = 0;
  std::vector<double> current_, partial_, totals_, blocks_;
};

}  // namespace gpf
