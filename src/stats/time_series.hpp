#pragma once
// Whole-run time series and the steady-state detector the lead uses to end the warm-up.
#include <cstdint>
#include <iosfwd>
#include <optional>
#include <vector>

#include "engine/config.hpp"
#include "engine/snapshot.hpp"
#include "stats/observable.hpp"

namespace gpf {

// Whole-run time series, recorded at every sample (warm-up included), and the steady-state
// detector. Collision counts come from the engine's cumulative counters, which must continue
// across a checkpoint (an engine restored from its checkpoint does).
class TimeSeries {
 public:
  // pattern: also the series of the largest structure factor of the disks' x along the channel
  // (structure_max below), and the steady-state test waits for it to level off too: a run of
  // [waves] is steady only once its clusters have stopped growing or merging.
  explicit TimeSeries(const EngineConfig& engine, bool pattern = false);
  void sample(const Snapshot& s, const Counters& counters);
  std::vector<Observable> results() const;

  // Earliest time since which flow rate Q(t) and kinetic energy (and with `pattern` the
  // structure) are all steady (steady_since_series on each, the latest of them); nullopt if not
  // (yet) steady.
  std::optional<double> steady_since(double window_cpp, double z = 3, int blocks = 10) const;

  void save(std::ostream& out) const;
  void load(std::istream& in);

  std::size_t size() const { return time_.size(); }
  const std::vector<double>& time() const { return time_; }
  const std::vector<double>& kinetic_energy() const { return energy_; }
  const std::vector<double>& temperature() const { return temperature_; }
  const std::vector<double>& flow_rate() const { return flow_; }
  const std::vector<double>& collisions_per_particle() const { return cpp_; }
  const std::vector<double>& tc_fraction() const { return tc_fraction_; }
  const std::vector<double>& structure_max() const { return structure_; }

  // max over n = 1 .. kPatternModes (wavelengths L / n >= 5 d) of S(k_n) = |sum_j exp(-i k_n
  // x_j)|^2 / N, k_n = 2 pi n / L: the structure factor of the disk centres along the channel,
  // 1 on average for independent disks (and at most a few for the largest of the modes), of
  // order N / n^2 for a few dense slugs.
  static double structure_max_of(const std::vector<double>& x, double length);
  static constexpr int kPatternModes = 16;

 private:
  EngineConfig engine_;
  bool pattern_ = false;
  std::vector<double> time_, energy_, temperature_, flow_, cpp_, tc_fraction_, structure_;
  std::uint64_t last_collisions_ = 0, last_tc_ = 0;
};

// The detector on one series v(t) with a clock c (collisions per particle, non-decreasing).
// 1. The last `window` of c is split into `blocks` equal blocks (in samples); their means must
//    show no slope: |slope| <= t_z x its standard error from the residuals, t_z the Student-t
//    value (blocks - 2 dof) at the two-sided level of z normal sigmas (4.3 for z = 3, 8 dof). Block
//    means over window / blocks are ~independent when that exceeds the correlation time, which is
//    what the caller's window must ensure.
// 2. Going back from that window in blocks of the same length, a block is consistent if its
//    mean is within t_z sigma_b sqrt(1 + 1/blocks) of the window's mean (blocks - 1 dof) (sigma_b =
//    scatter of the window's block means). The scan stops at the first two consecutive inconsistent
//    blocks (a single one at z = 3 is a ~0.3 % accident that a long run would hit); the steady
//    state starts at the earliest block after them.
// Returns the time at that start, nullopt if the data span less than `window` or fail step 1.
std::optional<double> steady_since_series(const std::vector<double>& time,
                                          const std::vector<double>& clock,
                                          const std::vector<double>& value, double window,
                                          double z = 3, int blocks = 10);

}  // namespace gpf
