#pragma once
// What gpf run reads while it samples, as stops of a RunSchedule: the statistics and the run
// summary every sample_every, the density-wave field on its own clock. gpf run, gpf bench and
// the sampling profile add these same stops, so the benchmarks time the protocol users run.
#include <cstdint>
#include <functional>
#include <vector>

#include "engine/snapshot.hpp"
#include "run/run_schedule.hpp"

namespace gpf {

class Simulation;
class ChannelStatistics;
class RunSummary;
class WaveField;

struct SamplingClock {
  double begin = 0, every = 0;  // sample k >= 1 at begin + k every
  std::uint64_t* samples = nullptr;
  double wave_origin = 0, wave_every = 0;  // wave sample k >= 0 at wave_origin + k wave_every
  std::uint64_t* wave_samples = nullptr;
};

class SamplingStops {
 public:
  // waves may be null (no [waves]).
  SamplingStops(Simulation& sim, ChannelStatistics& stats, RunSummary& summary, WaveField* waves)
      : sim_(sim), stats_(stats), summary_(summary), waves_(waves) {}
  // after_sample(snapshot) runs after each statistics sample (the run's time series, progress).
  void add_to(RunSchedule& schedule, const SamplingClock& clock,
              std::function<void(const Snapshot&)> after_sample = {});
  // The collisions while sampling: the statistics observe the engine and hand each collision on
  // to the run summary (one observer call feeds both). observe() before advancing, stop() after.
  void observe();
  void stop_observing();

 private:
  Simulation& sim_;
  ChannelStatistics& stats_;
  RunSummary& summary_;
  WaveField* waves_;
  Snapshot snap_;
  std::vector<DiskState> disks_;
  std::function<void(const Snapshot&)> after_sample_;
};

}  // namespace gpf
