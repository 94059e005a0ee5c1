#pragma once
// Helpers for the statistics tests: synthetic snapshots and lookup of results by path.
#include <gtest/gtest.h>

#include <map>
#include <random>
#include <string>
#include <vector>

#include "engine/config.hpp"
#include "engine/simulation.hpp"
#include "stats/channel_statistics.hpp"

namespace gpf::stats_test {

inline constexpr double kPi = 3.14159265358979323846;

inline EngineConfig box(int n, double length, double width, double gravity = 1,
                        BoundaryY by = BoundaryY::walls) {
  EngineConfig e;
  e.particles = n;
  e.length = length;
  e.width = width;
  e.gravity = gravity;
  e.boundary_y = by;
  return e;
}

inline Snapshot empty_snapshot(const EngineConfig& e, double time, int n) {
  Snapshot s;
  s.time = time;
  s.length = e.length;
  s.width = e.width;
  s.x.resize(n);
  s.y.resize(n);
  s.vx.resize(n);
  s.vy.resize(n);
  return s;
}

// Uniform positions over the whole L x W box, velocities filled by the caller.
inline Snapshot uniform_snapshot(const EngineConfig& e, double time, std::mt19937_64& rng) {
  Snapshot s = empty_snapshot(e, time, e.particles);
  std::uniform_real_distribution<double> ux(0, e.length), uy(0, e.width);
  for (int i = 0; i < e.particles; ++i) s.x[i] = ux(rng), s.y[i] = uy(rng);
  return s;
}

class Results {
 public:
  explicit Results(const std::vector<Observable>& obs) {
    for (const auto& o : obs) map_[o.path] = o;
  }
  const Observable& at(const std::string& path) const {
    auto it = map_.find(path);
    if (it == map_.end()) {
      ADD_FAILURE() << "no observable " << path;
      static Observable none{"", {}, {0.0}, "", ""};
      return none;
    }
    return it->second;
  }
  double operator()(const std::string& path, std::size_t k = 0) const {
    return at(path).values.at(k);
  }
  bool has(const std::string& path) const { return map_.count(path) > 0; }

 private:
  std::map<std::string, Observable> map_;
};

}  // namespace gpf::stats_test
