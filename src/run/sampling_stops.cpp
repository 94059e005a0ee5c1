#include "run/sampling_stops.hpp"

#include "engine/simulation.hpp"
#include "stats/channel_statistics.hpp"
#include "stats/run_summary.hpp"
#include "stats/wave_field.hpp"

namespace gpf {

void SamplingStops::add_to(RunSchedule& schedule, const SamplingClock& clock,
                           std::function<void(const Snapshot&)> after_sample) {
  after_sample_ = std::move(after_sample);
  schedule.add("sample", clock.begin, clock.every, 1, *clock.samples, [this](double) {
    sim_.snapshot(snap_);
    stats_.sample(snap_);
    summary_.sample(snap_);
    if (after_sample_) after_sample_(snap_);
  });
  if (waves_)
    schedule.add("waves", clock.wave_origin, clock.wave_every, 0, *clock.wave_samples,
                 [this](double t) {
                   sim_.states_at(t, disks_);
                   waves_->sample(t, disks_);
                 });
}

void SamplingStops::observe() {
  stats_.forward_collisions(&summary_);
  sim_.set_observer(&stats_);
}

void SamplingStops::stop_observing() {
  sim_.set_observer(nullptr);
  stats_.forward_collisions(nullptr);
}

}  // namespace gpf
