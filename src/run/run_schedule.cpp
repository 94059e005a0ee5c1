#include "run/run_schedule.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "engine/simulation.hpp"

namespace gpf {

void RunSchedule::add(std::string name, double origin, double every, int first, std::uint64_t& done,
                      Action action) {
  if (!(every > 0) || !std::isfinite(origin))
    throw std::invalid_argument("RunSchedule: the stop '" + name +
                                "' needs a finite origin and every > 0");
  stops_.push_back({std::move(name), origin, every, first, &done, std::move(action)});
}

double RunSchedule::next_stop() const {
  double next = kForever;
  for (const Stop& s : stops_) next = std::min(next, s.next());
  return next;
}

bool RunSchedule::advance(Simulation& sim, double t, std::uint64_t collision_units,
                          const Pause& pause) const {
  for (;;) {
    const double next = next_stop();
    const double target = std::max(sim.time(), std::min(next, t));
    for (;;) {
      const Simulation::Advance a = sim.advance_within(target, kBudget, collision_units);
      if (a == Simulation::Advance::collisions) return true;
      if (a == Simulation::Advance::time) break;
      if (pause) pause();
    }
    if (!std::isfinite(target))
      throw std::runtime_error(
          "no event is left to happen: the run cannot reach its collision target");
    if (!(next <= t)) return false;
    // Every stop due now, in the order added; a stop that lags (an origin before the engine's
    // time) is taken at the engine's time.
    const double now = sim.time();
    for (const Stop& s : stops_)
      while (s.next() <= now) {
        s.action(now);
        ++*s.done;
      }
    if (pause) pause();
    if (now >= t) return false;
  }
}

}  // namespace gpf
