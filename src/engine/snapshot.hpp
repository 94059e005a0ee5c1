#pragma once
// What the engine shows the rest of gpf: disk states at one time, the collisions it handles and
// its counters. Statistics, output and rendering include this, not the simulation itself.
#include <cstdint>
#include <vector>

namespace gpf {

struct DiskState {
  double x, y, vx, vy;
};

// Positions and velocities of all disks at one common time.
struct Snapshot {
  double time = 0;
  double length = 0, width = 0;
  std::vector<double> x, y, vx, vy;
};

enum class CollisionKind { pair, wall_low, wall_high };

// One collision as the statistics see it. For a pair, partner j receives the opposite impulse.
struct CollisionRecord {
  CollisionKind kind;
  int i, j;  // j = -1 for a wall
  double time;
  double x, y;         // centre of i at contact
  double dx, dy;       // r_i - r_j at contact (minimum image); 0 for a wall
  double dpx, dpy;     // momentum given to i (m = 1)
  double energy_loss;  // kinetic energy dissipated, >= 0
  bool tc_elastic;     // made elastic by the TC rule
};

class CollisionObserver {
 public:
  virtual ~CollisionObserver() = default;
  virtual void on_collision(const CollisionRecord& c) = 0;
};

struct Counters {
  std::uint64_t pair_collisions = 0;
  std::uint64_t wall_collisions = 0;
  std::uint64_t tc_elastic = 0;  // collisions (pair or wall) made elastic by the TC rule
  std::uint64_t cell_crossings = 0;
  std::uint64_t stale_events = 0;
  std::uint64_t storage_sorts = 0;  // renumberings of the storage (sort_storage)
  std::uint64_t collisions() const { return pair_collisions + wall_collisions; }
};

}  // namespace gpf
