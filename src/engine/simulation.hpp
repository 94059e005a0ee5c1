#pragma once
// Event-driven simulation of smooth inelastic disks in a channel (periodic in x, walls or
// periodic in y) under gravity along +x. One pending event per particle, local clocks, stale
// events detected by collision counters; all particles are brought to a common time only when
// the caller asks for it (advance_to, snapshot).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <istream>
#include <ostream>
#include <vector>

#include "engine/big_vector.hpp"
#include "engine/cell_grid.hpp"
#include "engine/config.hpp"
#include "engine/event_queue.hpp"
#include "engine/pair_batch.hpp"
#include "engine/snapshot.hpp"

namespace gpf {

// std::fmod(v, m) for m > 0, bit for bit, without its loop over the quotient's bits when
// 0 <= v < 2^52 m (the lab x of a long run adds a frame offset of thousands of L). fmod's result
// v - n m is exact; n = floor(v / m), or one more where the quotient rounds up to the next
// integer, and fma(-n, m, v) is exact once n is right.
inline double fast_fmod(double v, double m) {
  if (!(v >= 0 && v < 0x1p52 * m)) return std::fmod(v, m);
  const double n = double(static_cast<std::int64_t>(v / m));
  const double r = std::fma(-n, m, v);
  return r < 0 ? std::fma(-(n - 1), m, v) : r;
}

class Simulation {
 public:
  // Places the disks on a lattice with random vacancies and draws Maxwellian velocities, all
  // from config.seed. Throws std::invalid_argument if the configuration is impossible.
  explicit Simulation(const EngineConfig& config);
  // Starts from given states (tests); throws if disks overlap or leave the channel.
  Simulation(const EngineConfig& config, const std::vector<DiskState>& disks);

  // Processes every event up to time t and sets time() to t. No disk is moved for the caller:
  // each stays at the clock of its last event, and every read (snapshot, states_at,
  // kinetic_energy) extrapolates along the free flights. So when a caller stops, and how often,
  // never changes a bit of what follows: a run observed every step continues exactly as one
  // observed never.
  void advance_to(double t);
  // As advance_to(t), but processes at most max_events events and stops at the event that
  // brings collision_units_done() to collision_units: returns which came first. With `time`
  // every event up to t is done (time() is t); with `collisions` time() is the time of that
  // last event; with `budget` events before t are left and time() is unchanged. Calling it again
  // goes on with the same events in the same order, so a caller can watch a run's progress
  // between calls (run/stall_watch.hpp) and end exactly where an uninterrupted call would.
  enum class Advance { time, collisions, budget };
  Advance advance_within(double t, std::uint64_t max_events,
                         std::uint64_t collision_units = UINT64_MAX);
  // 2 pair + wall collisions: each disk counts its own. collisions_per_particle() is this / N,
  // and a target in collisions per particle is a whole number of these units.
  std::uint64_t collision_units_done() const {
    return 2 * counters_.pair_collisions + counters_.wall_collisions;
  }
  // The time of the next pending event (infinity if none).
  double next_event_time() { return queue_.top_time(); }
  // Lab-frame states of all disks at t (x in [0, L), periodic y in [0, W)), extrapolated along
  // their free flights; no event may be pending before t (as right after
  // advance_to(t)). In storage order, not id order: for fields that need no identities.
  // Throws std::invalid_argument if t < time(), std::logic_error if an event is due before t.
  void states_at(double t, std::vector<DiskState>& out) const;
  // Processes events until the given number of further collisions (pair + wall) happened;
  // time() is then the time of the last one. Returns early if no collision can come (no
  // event left, or 1000 N + 1e6 events in a row without one): check counters() after.
  void advance_collisions(std::uint64_t collisions);
  // Collisions per particle: (2 pair + wall) / N, each disk counting its own collisions.
  double collisions_per_particle() const;

  double time() const { return time_; }
  double frame_velocity() const { return frame_v_; }
  const EngineConfig& config() const { return config_; }
  const Counters& counters() const { return counters_; }
  const CellGrid& cells() const { return cells_; }
  int size() const { return static_cast<int>(disks_.size()); }

  // Disk states at time(), in id order, extrapolated along the free flights as states_at.
  void snapshot(Snapshot& out) const;
  double kinetic_energy() const;
  // How many times each disk (in id order) has crossed the periodic edges of the lab box since
  // the start: its unwrapped lab position is snapshot's x + image_x L (and y + image_y W where y
  // is periodic; 0 between walls). Counted from the crossings themselves, so exact however far
  // a disk travels between two reads.
  void images(std::vector<std::int32_t>& image_x, std::vector<std::int32_t>& image_y) const;

  void set_observer(CollisionObserver* observer) { observer_ = observer; }

  // Complete state (everything but the observer), so that a run restored from it continues bit
  // for bit as if never stopped. Binary, for the same build; load throws on a truncated or
  // foreign stream and then leaves the simulation unusable.
  void save(std::ostream& out) const;
  static Simulation load(std::istream& in);

  // Memory held by the engine's arrays (disks, predictions, cells, queue).
  std::size_t memory_bytes() const;

  // Re-orders the disks' storage in cell order, so that the candidates of a neighbour scan sit
  // in a few runs of memory instead of one cache line each (what a large system waits for once
  // the disks have moved away from their initial, sorted places). Invisible from outside:
  // snapshots, collision records, ids and the trajectory are those of a run without it. Called
  // by the engine itself when config().sort_storage, N >= kSortMinParticles and the disks have
  // crossed kSortCrossingsPerDisk cells each on average since the last sort.
  void sort_storage();
  // Where the disk with this id is stored now (diagnostics and tests).
  int storage_index(int id) const { return index_of_[id]; }
  static constexpr int kSortMinParticles = 16384;
  // From here on the engine's arrays (~190 bytes per disk, ~7.6 MB) outgrow the caches and
  // prefetch_bucket pays for itself: below it the prefetch costs time, above it saves up to half
  // (docs/performance.md).
  static constexpr int kPrefetchMinParticles = 40000;
  static constexpr int kSortCrossingsPerDisk = 8;

 private:
  Simulation() = default;
  // One cache line per disk: a record that straddles two lines costs a second miss on every
  // random access. The cell's column and row rather than its index: computing them from it
  // would take two integer divisions per prediction.
  struct alignas(64) Disk {
    double x, y, vx, vy;  // at local time t
    double t;
    double last_collision;  // for the TC rule
    std::uint32_t count;    // collisions so far: invalidates partners' predictions
    std::int32_t slot;      // place in its cell's member list
    std::int32_t ix, iy;    // its cell, cells_.index(ix, iy)
  };
  // The earliest collision known for a disk and its next cell crossing, and the disk's id (in
  // what would be padding: the pair order of a collision needs it beside the rest, where an
  // array of its own cost a cache miss per collision with a million disks).
  struct Pending {
    double collision_time;
    double crossing_time;
    std::int32_t partner;  // disk index, or kWallLow / kWallHigh / kNone
    std::uint32_t partner_count;
    std::int32_t crossing;  // 0: -x, 1: +x, 2: -y, 3: +y
    std::int32_t id;        // the id users know the disk by
  };
  static_assert(sizeof(Pending) == 32);
  static constexpr std::int32_t kNone = -1, kWallLow = -2, kWallHigh = -3;

  void init_common();
  void maybe_sort_storage() {
    if (counters_.cell_crossings >= next_sort_crossings_) sort_storage();
  }
  void schedule_next_sort();
  void sync(int i, double t);
  void process(int i, double t);
  // Starts loading what the events of a bucket just moved into the queue's heap will need.
  void prefetch_bucket();
  std::uint64_t prefetched_refill_ = 0;       // queue_.refills() when prefetch_bucket last ran
  std::vector<int> bucket_ids_;               // its scratch
  void collide_pair(int i, int j, double t);  // predicts both; the caller schedules them
  void collide_wall(int i, bool high, double t);
  void cross_cell(int i, double t);
  void predict(int i);  // full re-prediction of pending_[i], disk i at its own clock
  // Collisions of i with the disks of the cells at offsets [from, to] around (ix, iy), periodic
  // images included: the scans after a crossing, and full scans at the grid's edges (predict
  // scans an interior neighbourhood itself).
  template <int from_x, int to_x, int from_y, int to_y>
  [[gnu::noinline]] void scan_neighbourhood(int i, int ix, int iy, Pending& p);
  // Tests the first n candidates in the batch (shifts in it when `shifted`), padded to at least
  // min_lanes, and keeps in p the earliest collision before p.collision_time.
  [[gnu::always_inline]] void test_candidates(int i, int n, int min_lanes, bool shifted,
                                              Pending& p);
  void predict_crossing(int i, Pending& p);
  // pending_[i]'s earliest event into the queue; reschedule_top for the disk whose event is
  // being handled (the queue's top), schedule for any other.
  void schedule(int i);
  void reschedule_top(int i);
  void sync_all(double t);
  // After every event at time t: the storage sort and the frame check, each on its own count of
  // the engine's own work, so that both happen at the same events however the caller stops.
  void after_event(double t);
  std::uint64_t frame_check_interval() const;
  static constexpr std::uint64_t kFrameCheckEventsPerDisk = 4;
  std::uint64_t events_to_frame_check_ = 0;
  void follow_mean_flow(double t);  // re-centre the frame on the mean velocity if it drifted
  // Disk k's lab state at t >= its clock, x in [0, L) given the frame offset reduced to [0, L):
  // its free flight to t (unwrapped_state, x = frame x + offset), then wrapped into the box.
  DiskState lab_state(int k, double t, double reduced_offset) const;
  DiskState unwrapped_state(int k, double t, double reduced_offset) const;
  DiskState wrapped(DiskState s) const;
  double reduced_frame_offset(double t) const;
  double frame_offset(double t) const { return frame_x_ + frame_v_ * (t - frame_t_); }
  // Lab-frame x in [0, L) of a frame position at time t.
  double lab_x(double x, double t) const {
    const double L = config_.length;
    double lab = fast_fmod(x + frame_offset(t), L);
    if (lab < 0) lab += L;
    return lab < L ? lab : 0.0;
  }

  EngineConfig config_;
  double lo_ = 0.5, hi_ = 0.5;  // range of centres between the walls
  double time_ = 0;
  BigVector<Disk> disks_;
  // Storage index k holds the disk users know as pending_[k].id; index_of_ is the inverse.
  BigVector<std::int32_t> index_of_;
  std::uint64_t next_sort_crossings_ = 0;  // cell_crossings count of the next automatic sort
  BigVector<Pending> pending_;
  CellGrid cells_;
  EventQueue queue_;
  PairBatch batch_;  // scratch arrays of scan_neighbourhood
  // Room for every candidate of a full 3 x 3 scan, padding and the slot-copy overrun.
  static constexpr int kPadSlots = 12;
  static_assert(sizeof(Disk) == PairBatch::kRecordDoubles * sizeof(double) &&
                offsetof(Disk, x) == 0 && offsetof(Disk, t) == 4 * sizeof(double));
  void reserve_scratch() {
    batch_.reserve(9 * cells_.capacity() + kPadSlots + 16 + CellGrid::kCopySlots);
  }
  Counters counters_;
  CollisionObserver* observer_ = nullptr;
  // Frame moving at frame_v_ along x: lab x = frame x + frame_offset(t), lab vx = vx + frame_v_.
  // frame_x_ is kept in [0, L); frame_wraps_ counts the L it shed, for the images.
  double frame_v_ = 0, frame_x_ = 0, frame_t_ = 0;
  std::int64_t frame_wraps_ = 0;
  // Per disk (storage order): the L (x) and W (y) its frame position shed at the periodic edges.
  struct Wraps {
    std::int32_t x, y;
  };
  BigVector<Wraps> wraps_;
};

}  // namespace gpf
