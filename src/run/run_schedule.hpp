#pragma once
// The stops of a run: each a reader of the state (a statistics sample, a trajectory frame, a
// rendered frame, a wave-field sample), taken at origin + k every for k = first, first + 1, ...
// as the engine advances, earliest first and, at one time, in the order they were added. The
// engine never moves a disk for a reader (engine/simulation.hpp), so which stops a run has, and
// how often, never changes a bit of its trajectory: gpf run, gpf bench and the sampling profile
// all advance through this one schedule.
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace gpf {

class Simulation;

class RunSchedule {
 public:
  // action(t) reads the state at time t (the engine stands at t).
  using Action = std::function<void(double t)>;
  // Called after every budget of events and after every group of stops: watching the run,
  // its progress, signals and checkpoints. May throw to end the run.
  using Pause = std::function<void()>;
  // Events between two pauses: about a second of the engine's work at most.
  static constexpr std::uint64_t kBudget = std::uint64_t{1} << 21;
  static constexpr double kForever = std::numeric_limits<double>::infinity();

  // A stop at origin + (first + done) every; done counts the stops taken and lives with the
  // caller (in a checkpoint), so that a resumed run takes the next one. every > 0.
  void add(std::string name, double origin, double every, int first, std::uint64_t& done,
           Action action);
  void clear() { stops_.clear(); }

  // The time of the next stop (kForever if none).
  double next_stop() const;

  // Advances to t, taking every stop due at or before t, and stops early at the event that
  // brings the engine's collision units (Simulation::collision_units_done) to collision_units.
  // Returns true if that target was reached, false if t was. A stop at a time with events still
  // due is taken once they are done. Throws std::runtime_error if t is kForever and the engine
  // has no event left to reach its target with.
  bool advance(Simulation& sim, double t, std::uint64_t collision_units = UINT64_MAX,
               const Pause& pause = {}) const;

 private:
  struct Stop {
    std::string name;
    double origin, every;
    int first;
    std::uint64_t* done;
    Action action;
    double next() const { return origin + double(std::uint64_t(first) + *done) * every; }
  };
  std::vector<Stop> stops_;
};

}  // namespace gpf
