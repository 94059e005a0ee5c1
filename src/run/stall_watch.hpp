#pragma once
// Watches a run's progress while the engine works, so that a scene that cannot get on ends in an
// error naming the cause instead of running forever (docs/scenes.md#runs-that-cannot-progress):
//   - inelastic collapse: disks colliding ever more often in ever shorter times, the collision
//     rate per particle per unit time diverging while simulated time stands nearly still (low
//     e_n without the TC model);
//   - simulated time that no longer advances at all (events at one and the same time);
//   - collisions that have all but stopped (disks that came to rest, a gas that cooled down), so
//     that the collision target would take practically forever.
// All three are measured against the scene's expected collision rate (run_estimate.hpp) with
// margins of many orders of magnitude: a live flow never comes near them.
#include <cstdint>
#include <stdexcept>
#include <string>

#include "scene/scene.hpp"

namespace gpf {

class Simulation;

class StallError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class StallWatch {
 public:
  // Events the engine processes between two looks (about a second's work at most).
  static constexpr std::uint64_t kBudget = std::uint64_t{1} << 21;
  // A budget whose collision rate exceeds the expected one this many times is a collapse.
  static constexpr double kDivergence = 1e5;
  // Over a window of this many expected collisions per particle, fewer than kStopped times as
  // many: the collisions have stopped.
  static constexpr double kWindow = 100;
  static constexpr double kStopped = 1e-6;

  // rate: collisions per particle per unit time expected of the scene.
  StallWatch(const Scene& scene, double rate);

  // Where the engine is now; call before a stretch of budgets (and whenever the run resumes).
  void mark(Simulation& sim);
  // After each budget (and at the end of each step of the run): throws StallError if the run
  // has stalled since the last look.
  void look(Simulation& sim);

 private:
  [[noreturn]] void collapse(double rate, double time) const;
  std::string remedy() const;
  std::string restitution() const;
  const Scene& scene_;
  double rate_;
  double last_time_ = 0, last_cpp_ = 0;      // at the last look
  double window_time_ = 0, window_cpp_ = 0;  // where the current window began
  bool marked_ = false;
};

}  // namespace gpf
