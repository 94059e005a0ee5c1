#include "engine/simulation.hpp"

#include <emmintrin.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "engine/archive.hpp"
#include "engine/collision_rules.hpp"
#include "engine/initial_state.hpp"
#include "engine/prediction.hpp"

namespace gpf {
namespace {

void check_config(const EngineConfig& c) {
  auto fail = [](const std::string& what) { throw std::invalid_argument(what); };
  if (c.particles < 1) fail("particles must be >= 1");
  if (!(c.length >= 3)) fail("channel length must be >= 3 d");
  if (c.boundary_y == BoundaryY::walls && !(c.width > 1)) fail("width must be > d with walls");
  if (c.boundary_y == BoundaryY::periodic && !(c.width >= 3))
    fail("width must be >= 3 d when periodic");
  if (!(c.gravity >= 0) || !std::isfinite(c.gravity)) fail("gravity must be finite and >= 0");
  if (!(c.e_n > 0 && c.e_n <= 1)) fail("e_n must be in (0, 1]");
  if (!(c.e_w > 0 && c.e_w <= 1)) fail("e_w must be in (0, 1]");
  if (!(c.beta_w >= 0 && c.beta_w <= 1)) fail("beta_w must be in [0, 1]");
  if (!(c.tc >= 0)) fail("tc must be >= 0");
  if (!(c.temperature > 0) || !std::isfinite(c.temperature)) fail("temperature must be > 0");
  if (!(c.cell_size == 0 || c.cell_size >= 1)) fail("cell_size must be 0 (automatic) or >= 1");
}

// Dense systems run fastest with the smallest cells (edge d: fewest pair tests per prediction);
// less dense ones with cells of about two mean spacings s = 1/sqrt(n): since pair tests are
// batched and vectorised, a few more of them cost less than the crossings they save. Measured
// with the batched kernel on channels at nu = 0.015, 0.1, 0.3, 0.56 and case a (optima about
// 13-20, 3, 2, 1, 1; this rule gives 13, 4.1, 1.7, 1, 1).
double automatic_cell_edge(const EngineConfig& c) {
  const double density = c.particles / (c.length * c.width);
  return std::max(1.0, 2.0 * std::sqrt(1.0 / density) - 1.5);
}

}  // namespace

Simulation::Simulation(const EngineConfig& config) : config_(config) {
  check_config(config_);
  std::vector<DiskState> disks = lattice_placement(config_);
  draw_maxwellian(disks, config_.temperature, config_.seed);
  disks_.resize(disks.size());
  for (size_t i = 0; i < disks.size(); ++i)
    disks_[i] = {disks[i].x, disks[i].y, disks[i].vx, disks[i].vy, 0, 0, 0, 0, 0, 0};
  init_common();
}

Simulation::Simulation(const EngineConfig& config, const std::vector<DiskState>& disks)
    : config_(config) {
  config_.particles = static_cast<int>(disks.size());
  check_config(config_);
  disks_.resize(disks.size());
  for (size_t i = 0; i < disks.size(); ++i) {
    const auto& d = disks[i];
    if (!std::isfinite(d.x) || !std::isfinite(d.y) || !std::isfinite(d.vx) || !std::isfinite(d.vy))
      throw std::invalid_argument("disk " + std::to_string(i) + " has a non-finite state");
    double x = std::fmod(d.x, config_.length);
    if (x < 0) x += config_.length;
    double y = d.y;
    if (config_.boundary_y == BoundaryY::periodic) {
      y = std::fmod(y, config_.width);
      if (y < 0) y += config_.width;
    } else if (y < 0.5 || y > config_.width - 0.5) {
      throw std::invalid_argument("disk " + std::to_string(i) + " is outside the walls");
    }
    disks_[i] = {x, y, d.vx, d.vy, 0, 0, 0, 0, 0, 0};
  }
  init_common();
  // Overlap check with the engine's own cells: every pair within d sits in neighbouring cells.
  for (int i = 0; i < size(); ++i) {
    const int ix = disks_[i].ix, iy = disks_[i].iy;
    for (int oy = -1; oy <= 1; ++oy) {
      const int r = cells_.row(iy + oy);
      if (r < 0) continue;
      for (int ox = -1; ox <= 1; ++ox) {
        const int cell = cells_.index(cells_.wrap_x(ix + ox), r);
        for (int s = 0; s < cells_.count(cell); ++s) {
          const int j = cells_.members(cell)[s];
          if (j <= i) continue;
          double dx = disks_[i].x - disks_[j].x, dy = disks_[i].y - disks_[j].y;
          dx -= config_.length * std::nearbyint(dx / config_.length);
          if (cells_.periodic_y()) dy -= config_.width * std::nearbyint(dy / config_.width);
          if (dx * dx + dy * dy < 1.0)
            throw std::invalid_argument("disks " + std::to_string(i) + " and " + std::to_string(j) +
                                        " overlap");
        }
      }
    }
  }
}

void Simulation::init_common() {
  lo_ = 0.5;
  hi_ = config_.width - 0.5;
  const double edge = config_.cell_size > 0 ? config_.cell_size : automatic_cell_edge(config_);
  cells_ = CellGrid(config_.length, config_.width, config_.boundary_y == BoundaryY::periodic, edge,
                    size());
  for (int i = 0; i < size(); ++i) {
    Disk& d = disks_[i];
    d.t = 0;
    d.last_collision = -kNever;
    d.count = 0;
    const int cell = cells_.cell_of(d.x, d.y);
    d.ix = cells_.ix(cell);
    d.iy = cells_.iy(cell);
    d.slot = cells_.insert(i, cell);
  }
  pending_.assign(size(), Pending{kNever, kNever, kNone, 0, 0, 0});
  wraps_.assign(size(), Wraps{0, 0});
  events_to_frame_check_ = frame_check_interval();
  index_of_.resize(size());
  for (int i = 0; i < size(); ++i) pending_[i].id = index_of_[i] = i;
  schedule_next_sort();
  reserve_scratch();
  queue_.reset(size());
  for (int i = 0; i < size(); ++i) predict(i), schedule(i);
  queue_.retune_now();
}

std::size_t Simulation::memory_bytes() const {
  return disks_.capacity() * sizeof(Disk) + pending_.capacity() * sizeof(Pending) +
         index_of_.capacity() * sizeof(std::int32_t) + cells_.memory_bytes() +
         queue_.memory_bytes();
}

void Simulation::schedule_next_sort() {
  next_sort_crossings_ =
      config_.sort_storage && size() >= kSortMinParticles
          ? counters_.cell_crossings + std::uint64_t(kSortCrossingsPerDisk) * std::uint64_t(size())
          : UINT64_MAX;
}

void Simulation::sort_storage() {
  const int n = size();
  // New order: cell by cell (rows of cells along x), members in their slot order, so that cell
  // scans visit candidates in the same order as before and pair times come out identical.
  std::vector<std::int32_t> old_of;
  old_of.reserve(n);
  const int cells = cells_.nx() * cells_.ny();
  for (int c = 0; c < cells; ++c)
    for (int s = 0; s < cells_.count(c); ++s) old_of.push_back(cells_.members(c)[s]);
  if (static_cast<int>(old_of.size()) != n) throw std::logic_error("sort_storage: lost a disk");
  std::vector<std::int32_t> new_of(n);
  for (int k = 0; k < n; ++k) new_of[old_of[k]] = k;
  BigVector<Disk> disks(n);
  BigVector<Pending> pending(n);
  BigVector<Wraps> wraps(n);
  for (int k = 0; k < n; ++k) {
    const int old = old_of[k];
    disks[k] = disks_[old];
    wraps[k] = wraps_[old];
    pending[k] = pending_[old];
    if (pending[k].partner >= 0) pending[k].partner = new_of[pending[k].partner];
    index_of_[pending[k].id] = k;
  }
  disks_.swap(disks);
  pending_.swap(pending);
  wraps_.swap(wraps);
  cells_.renumber(new_of);
  queue_.renumber(new_of);
  ++counters_.storage_sorts;
  schedule_next_sort();
}

double Simulation::collisions_per_particle() const {
  return (2.0 * counters_.pair_collisions + counters_.wall_collisions) / size();
}

void Simulation::sync(int i, double t) {
  Disk& d = disks_[i];
  const double dt = t - d.t;
  if (dt == 0) return;
  const double gdt = config_.gravity * dt;
  d.x += (d.vx + 0.5 * gdt) * dt;
  d.vx += gdt;
  d.y += d.vy * dt;
  d.t = t;
}

void Simulation::sync_all(double t) {
  for (int i = 0; i < size(); ++i) sync(i, t);
}

void Simulation::after_event(double t) {
  maybe_sort_storage();
  if (--events_to_frame_check_ == 0) [[unlikely]] {
    events_to_frame_check_ = frame_check_interval();
    if (config_.comoving_frame) follow_mean_flow(t);
  }
}

std::uint64_t Simulation::frame_check_interval() const {
  return kFrameCheckEventsPerDisk * std::uint64_t(size());
}

void Simulation::follow_mean_flow(double t) {
  // Summed in the users' order of disks, whatever the storage order: the same bits with or
  // without sort_storage. Each velocity at t, as sync() would make it, without moving a disk.
  const double g = config_.gravity;
  double mean = 0, square = 0;
  for (int id = 0; id < size(); ++id) {
    const Disk& d = disks_[index_of_[id]];
    const double vx = d.vx + g * (t - d.t);
    mean += vx, square += vx * vx;
  }
  mean /= size();
  const double spread = std::sqrt(std::max(square / size() - mean * mean, 0.0));
  // Re-centring costs a full re-prediction (about one collision per disk), so only when the
  // mean has drifted by a good fraction of the spread of velocities: crossings then matter.
  if (!(std::fabs(mean) > 0.25 * spread && std::fabs(mean) > 1e-12)) return;
  sync_all(t);
  const double L = config_.length;
  const double offset = frame_offset(t);
  const double wrapped = std::fmod(offset, L);
  frame_wraps_ += std::llround((offset - wrapped) / L);
  frame_x_ = wrapped;
  frame_t_ = t;
  frame_v_ += mean;
  for (Disk& d : disks_) d.vx -= mean;
  for (int i = 0; i < size(); ++i) predict(i), schedule(i);
}

void Simulation::advance_to(double t) {
  if (t < time_) throw std::invalid_argument("advance_to: time runs forward only");
  while (queue_.top_time() <= t) {
    const double te = queue_.top_time();
    process(queue_.top(), te);
    after_event(te);
  }
  time_ = t;
}

Simulation::Advance Simulation::advance_within(double t, std::uint64_t max_events,
                                               std::uint64_t collision_units) {
  if (t < time_) throw std::invalid_argument("advance_within: time runs forward only");
  for (std::uint64_t k = 0; k < max_events; ++k) {
    if (collision_units_done() >= collision_units) return Advance::collisions;
    const double te = queue_.top_time();
    if (!(te <= t) || te == kNever) {
      if (t < kNever) time_ = t;  // never infinity: with no event left time() stays
      return Advance::time;
    }
    process(queue_.top(), te);
    after_event(te);
    // The time of the event that reached the target: a caller reads the disks there.
    if (collision_units_done() >= collision_units) {
      time_ = te;
      return Advance::collisions;
    }
  }
  if (!(queue_.top_time() <= t)) {
    time_ = t;
    return Advance::time;
  }
  return Advance::budget;
}

double Simulation::reduced_frame_offset(double t) const {
  // Reduced once: each disk's frame x lies in its cell, i.e. in [0, L] up to round-off, so one
  // subtraction or addition of L wraps the sum.
  const double L = config_.length;
  double offset = std::fmod(frame_offset(t), L);
  if (offset < 0) offset += L;
  if (!(offset < L)) offset = 0;
  return offset;
}

inline DiskState Simulation::unwrapped_state(int k, double t, double offset) const {
  const Disk& d = disks_[k];
  // As sync(): the same expressions, so that the states are those of a disk moved to t.
  const double dt = t - d.t;
  const double gdt = config_.gravity * dt;
  return {d.x + (d.vx + 0.5 * gdt) * dt + offset, d.y + d.vy * dt, (d.vx + gdt) + frame_v_, d.vy};
}

inline DiskState Simulation::lab_state(int k, double t, double offset) const {
  return wrapped(unwrapped_state(k, t, offset));
}

inline DiskState Simulation::wrapped(DiskState s) const {
  const double L = config_.length, W = config_.width;
  double x = s.x, y = s.y;
  // With masks: whether a disk's x wraps depends on the offset, a coin toss for a branch.
  const __m128d v = _mm_set_sd(x), l = _mm_set_sd(L);
  const __m128d below = _mm_sub_sd(v, _mm_and_pd(_mm_cmpge_sd(v, l), l));
  x = _mm_cvtsd_f64(_mm_add_sd(below, _mm_and_pd(_mm_cmplt_sd(below, _mm_setzero_pd()), l)));
  if (!(x >= 0 && x < L)) [[unlikely]] {  // -tiny + L rounded to L, or far out
    x = std::fmod(x, L);
    if (x < 0) x += L;
    if (!(x < L)) x = 0;
  }
  if (cells_.periodic_y()) {
    y = y < 0 ? y + W : y;
    y = y >= W ? y - W : y;
  }
  return {x, y, s.vx, s.vy};
}

void Simulation::states_at(double t, std::vector<DiskState>& out) const {
  if (t < time_) throw std::invalid_argument("states_at: t is before the simulation's time");
  const int n = size();
  // Between time() and t an event may still be pending: look (only then, so that the usual
  // call, at time(), costs nothing extra).
  if (t > time_)
    for (int i = 0; i < n; ++i)
      if (queue_.time_of(i) < t) throw std::logic_error("states_at: an event is due before t");
  const double offset = reduced_frame_offset(t);
  out.resize(n);
  DiskState* o = out.data();
  for (int i = 0; i < n; ++i) o[i] = lab_state(i, t, offset);
}

void Simulation::advance_collisions(std::uint64_t collisions) {
  const std::uint64_t target = counters_.collisions() + collisions;
  // Gives up after this many events without a collision: a system that can no longer collide
  // (one disk in a periodic box) would otherwise cross cells forever. A dilute channel has a few
  // crossings per collision, so the bound is never near a live run.
  const std::uint64_t patience = 1000 * std::uint64_t(size()) + 1000000;
  std::uint64_t idle = 0, seen = counters_.collisions();
  double last = time_;
  while (counters_.collisions() < target && queue_.top_time() < kNever && idle < patience) {
    last = queue_.top_time();
    process(queue_.top(), last);
    after_event(last);
    const std::uint64_t now = counters_.collisions();
    idle = (idle + 1) & -std::uint64_t(now == seen);  // no branch on the kind of event
    seen = now;
  }
  time_ = last;
}

void Simulation::prefetch_bucket() {
  // With a million disks an event waits on main memory for its disk's records, the cells around
  // it and the disks in them, one miss after the other. When the queue moves a bucket into its
  // heap it knows the next ~128 events: asking for all their data then, in passes (records; the
  // cells they name; the disks those name), overlaps the misses of all of them, and the data
  // (~100 kB) stays in the 1 MB L2 until the events come. The partners of the predicted pair
  // collisions are included: both disks of a collision are re-predicted. At N = 1e6 this saves a
  // sixth to a quarter of the time per collision (docs/performance.md).
  std::vector<int>& ids = bucket_ids_;
  ids.clear();
  queue_.for_each_in_heap([&](int id) { ids.push_back(id); });
  for (const int id : ids) {
    __builtin_prefetch(&disks_[id]);
    __builtin_prefetch(&pending_[id]);
    queue_.prefetch(id);
  }
  const std::size_t events = ids.size();  // the partners are appended after them
  for (std::size_t k = 0; k < events; ++k) {
    const int j = pending_[ids[k]].partner;
    if (j < 0) continue;
    ids.push_back(j);
    __builtin_prefetch(&disks_[j]);
    __builtin_prefetch(&pending_[j]);
    queue_.prefetch(j);
  }
  // The rows below, at and above a disk's cell, three cells each (contiguous blocks); clamped
  // into the grid rather than wrapped: a hint need not be exact.
  const int nx = cells_.nx(), cells = nx * cells_.ny();
  const int stride = cells_.block_stride();
  const auto row = [&](const Disk& d, int oy) {
    return cells_.block_of(std::clamp(cells_.index(d.ix, d.iy) + oy * nx - 1, 0, cells - 3));
  };
  for (const int id : ids)
    for (int oy = -1; oy <= 1; ++oy) {
      const char* b = reinterpret_cast<const char*>(row(disks_[id], oy));
      __builtin_prefetch(b);
      __builtin_prefetch(b + 3 * stride * sizeof(int) - 1);
    }
  // Four slots per cell whatever its count, those past it replaced by the disk itself (already
  // asked for): a loop to the count would be a coin toss per cell.
  for (const int id : ids)
    for (int oy = -1; oy <= 1; ++oy) {
      const int* b = row(disks_[id], oy);
      for (int c = 0; c < 3; ++c, b += stride)
#pragma GCC unroll 4
        for (int s = 0; s < 4; ++s) __builtin_prefetch(&disks_[s < b[0] ? b[1 + s] : id]);
    }
}

void Simulation::process(int i, double t) {
  if (queue_.refills() != prefetched_refill_) {
    prefetched_refill_ = queue_.refills();
    if (size() >= kPrefetchMinParticles) prefetch_bucket();
  }
  // Start loading the records of the likely next events: with a million disks each event's disk
  // is a cache miss, which this overlaps with the work on the current one.
  for (int k = 0; k < 2; ++k) {
    const int next = queue_.runner_up(k);
    if (next < 0) continue;
    __builtin_prefetch(&disks_[next]);
    __builtin_prefetch(&pending_[next]);
  }
  const Pending& p = pending_[i];
  if (p.crossing_time <= p.collision_time) {
    cross_cell(i, t);
  } else if (p.partner == kWallLow || p.partner == kWallHigh) {
    collide_wall(i, p.partner == kWallHigh, t);
  } else if (disks_[p.partner].count == p.partner_count) {
    // If the partner predicted this same collision at the same time, which of the two events
    // the queue hands out first depends on the storage order (sort_storage): order the pair by
    // id then, so that the record's i and j do not.
    const int j = p.partner;
    const Pending& q = pending_[j];
    // Selects: the partner predicted the same collision about half the time, at random.
    const bool swap = (q.partner == i) & (q.collision_time == t) & (p.id > q.id);
    const int first = i ^ ((i ^ j) & -static_cast<int>(swap));  // swap ? j : i, which GCC
    collide_pair(first, i ^ j ^ first, t);                      // compiles to a branch
    reschedule_top(i);
    schedule(j);
  } else {
    // The partner collided since this was predicted: predict afresh from here.
    ++counters_.stale_events;
    sync(i, t);
    predict(i);
    reschedule_top(i);
  }
}

void Simulation::collide_pair(int i, int j, double t) {
  sync(i, t);
  sync(j, t);
  Disk& a = disks_[i];
  Disk& b = disks_[j];
  double dx = a.x - b.x, dy = a.y - b.y;
  const double L = config_.length, W = config_.width;
  if (dx > 0.5 * L)
    dx -= L;
  else if (dx < -0.5 * L)
    dx += L;
  if (cells_.periodic_y()) {
    if (dy > 0.5 * W)
      dy -= W;
    else if (dy < -0.5 * W)
      dy += W;
  }
  // Counted as TC-elastic only where the rule changed something (e_n < 1).
  const bool elastic =
      config_.e_n < 1 && tc_makes_elastic(t, a.last_collision, b.last_collision, config_.tc);
  const PairImpulse imp =
      pair_impulse(dx, dy, a.vx - b.vx, a.vy - b.vy, elastic ? 1.0 : config_.e_n);
  a.vx += imp.dvx;
  a.vy += imp.dvy;
  b.vx -= imp.dvx;
  b.vy -= imp.dvy;
  a.last_collision = b.last_collision = t;
  ++a.count;
  ++b.count;
  ++counters_.pair_collisions;
  if (elastic) ++counters_.tc_elastic;
  if (observer_)
    observer_->on_collision({CollisionKind::pair, pending_[i].id, pending_[j].id, t, lab_x(a.x, t),
                             a.y, dx, dy, imp.dvx, imp.dvy, imp.energy_loss, elastic});
  predict(i);
  predict(j);
}

void Simulation::collide_wall(int i, bool high, double t) {
  sync(i, t);
  Disk& a = disks_[i];
  a.y = high ? hi_ : lo_;  // remove round-off: the centre is exactly at the wall
  const bool elastic =
      config_.e_w < 1 && tc_makes_elastic(t, a.last_collision, -kNever, config_.tc);
  const double lab_vx = a.vx + frame_v_;  // the wall is at rest in the lab
  const double e = elastic ? 1.0 : config_.e_w;
  const WallVelocity v = wall_bounce(lab_vx, a.vy, e, config_.beta_w);
  // Written as a sum of non-negative terms: exactly 0 when nothing is lost, never negative.
  const double loss =
      0.5 * ((1 - config_.beta_w * config_.beta_w) * lab_vx * lab_vx + (1 - e * e) * a.vy * a.vy);
  const double dpx = v.vx - lab_vx, dpy = v.vy - a.vy;
  a.vx = v.vx - frame_v_;
  a.vy = v.vy;
  a.last_collision = t;
  ++a.count;
  ++counters_.wall_collisions;
  if (elastic) ++counters_.tc_elastic;
  if (observer_)
    observer_->on_collision({high ? CollisionKind::wall_high : CollisionKind::wall_low,
                             pending_[i].id, -1, t, lab_x(a.x, t), a.y, 0.0, 0.0, dpx, dpy, loss,
                             elastic});
  predict(i);
  reschedule_top(i);
}

void Simulation::cross_cell(int i, double t) {
  sync(i, t);
  ++counters_.cell_crossings;
  Disk& d = disks_[i];
  Pending& p = pending_[i];
  int ix = d.ix, iy = d.iy;
  disks_[cells_.remove(cells_.index(ix, iy), d.slot)].slot = d.slot;
  const int nx = cells_.nx(), ny = cells_.ny();
  switch (p.crossing) {
    case 0:
      if (ix == 0) ix = nx, d.x += config_.length, --wraps_[i].x;
      --ix;
      break;
    case 1:
      if (++ix == nx) ix = 0, d.x -= config_.length, ++wraps_[i].x;
      break;
    case 2:
      if (iy == 0) iy = ny, d.y += config_.width, --wraps_[i].y;
      --iy;
      break;
    default:
      if (++iy == ny) iy = 0, d.y -= config_.width, ++wraps_[i].y;
      break;
  }
  d.ix = ix;
  d.iy = iy;
  d.slot = cells_.insert(i, cells_.index(ix, iy));
  // Only the column (x move) or row (y move) beyond the new cell holds new neighbours.
  switch (p.crossing) {
    case 0:
      scan_neighbourhood<-1, -1, -1, 1>(i, ix, iy, p);
      break;
    case 1:
      scan_neighbourhood<1, 1, -1, 1>(i, ix, iy, p);
      break;
    case 2:
      scan_neighbourhood<-1, 1, -1, -1>(i, ix, iy, p);
      break;
    default:
      scan_neighbourhood<-1, 1, 1, 1>(i, ix, iy, p);
      break;
  }
  predict_crossing(i, p);
  reschedule_top(i);
}

inline void Simulation::test_candidates(int i, int n, int min_lanes, bool shifted, Pending& p) {
  // Padded with i itself (never found approaching itself) to a whole number of vectors, and to at
  // least min_lanes: the loops over candidates then nearly always run the same number of times,
  // and their exits are predicted.
  int* id = batch_.id();
  const int lanes = n <= min_lanes ? min_lanes : (n + 3) & ~3;
  // A fixed number of padding stores (the batch has room): a loop to `lanes` would exit at a
  // different count nearly every time, a mispredict per scan.
  static_assert(kPadSlots >= PairBatch::kFullScanLanes);
  for (int s = 0; s < kPadSlots; ++s) id[n + s] = i;
  for (int s = n + kPadSlots; s < lanes; ++s) id[s] = i;  // a crowded neighbourhood only
  const Disk& a = disks_[i];
  double best = p.collision_time;
  const int first = batch_.earliest_in_records(lanes, shifted, id, &disks_[0].x, a.x, a.y, a.vx,
                                               a.vy, a.t, config_.gravity, best);
  if (first >= 0) {
    p.collision_time = best;
    p.partner = id[first];
    p.partner_count = disks_[p.partner].count;
  }
}

// Collisions of i with the members of the cells at offsets [from, to] around (ix, iy): their
// indices are gathered into the batch, cell by cell in a fixed order, then their states tested all
// at once. A disk is always inside its listed cell (up to round-off) at the current time, because
// its crossing event would otherwise have come first; cells reached across a periodic edge carry
// the image shift.
// The offsets are template arguments so that the cell loops unroll: with run-time bounds the mix
// of full scans and crossing scans cost three mispredicts per scan.
template <int from_x, int to_x, int from_y, int to_y>
void Simulation::scan_neighbourhood(int i, int ix, int iy, Pending& p) {
  const double L = config_.length, W = config_.width;
  const int nx = cells_.nx(), ny = cells_.ny();
  int* id = batch_.id();
  int n = 0, visited = 0;
  constexpr int kCells = (to_x - from_x + 1) * (to_y - from_y + 1);
  int ends[kCells];
  double cell_sx[kCells], cell_sy[kCells];
  bool shifted = false;
#pragma GCC unroll 3
  for (int oy = from_y; oy <= to_y; ++oy) {
    int r = iy + oy;
    double shift_y = 0;
    if (r < 0 || r >= ny) {
      if (!cells_.periodic_y()) continue;
      shift_y = r < 0 ? W : -W;
      r = r < 0 ? r + ny : r - ny;
    }
#pragma GCC unroll 3
    for (int ox = from_x; ox <= to_x; ++ox) {
      int c = ix + ox;
      double shift_x = 0;
      if (c < 0)
        c += nx, shift_x = L;
      else if (c >= nx)
        c -= nx, shift_x = -L;
      n = cells_.append_members(cells_.index(c, r), id, n);
      ends[visited] = n;
      cell_sx[visited] = shift_x;
      cell_sy[visited] = shift_y;
      ++visited;
      shifted |= shift_x != 0 || shift_y != 0;
    }
  }
  if (shifted) {
    double *sx = batch_.shift_x(), *sy = batch_.shift_y();
    for (int q = 0, s = 0; q < visited; ++q)
      for (; s < ends[q]; ++s) sx[s] = cell_sx[q], sy[s] = cell_sy[q];
  }
  // A little above the usual count, the disk itself included.
  test_candidates(i, n, kCells == 9 ? PairBatch::kFullScanLanes : 4, shifted, p);
}

void Simulation::predict_crossing(int i, Pending& p) {
  const Disk& d = disks_[i];
  const int ix = d.ix, iy = d.iy;
  const double ex = cells_.edge_x(), ey = cells_.edge_y();
  // With walls the outer rows have no outer edge: the wall comes first.
  const bool walls = !cells_.periodic_y();
  const double ylo = (walls && iy == 0) ? -kNever : iy * ey;
  const double yhi = (walls && iy == cells_.ny() - 1) ? kNever : (iy + 1) * ey;
  Crossing cx, cy;
  if (config_.gravity > 0) {
    cx = gravity_crossing(d.x, d.vx, config_.gravity, ix * ex, (ix + 1) * ex);
    cy = linear_crossing(d.y, d.vy, ylo, yhi);
  } else {
    linear_crossings(d.x, d.y, d.vx, d.vy, ix * ex, (ix + 1) * ex, ylo, yhi, cx, cy);
  }
  // Selects, not a branch: which edge comes first is a coin toss. Indexed, because GCC makes
  // `along_x ? cx.time : cy.time` a branch.
  const bool along_x = cx.time <= cy.time;
  const double times[2] = {cy.time, cx.time};
  const int sides[2] = {2 + (cy.dir > 0), cx.dir > 0};
  p.crossing_time = d.t + times[along_x];
  p.crossing = sides[along_x];
}

void Simulation::predict(int i) {
  const Disk& d = disks_[i];
  Pending& p = pending_[i];
  p.collision_time = kNever;
  p.partner = kNone;
  if (!cells_.periodic_y()) {
    const double tw = wall_time(d.y, d.vy, lo_, hi_);
    if (tw < kNever) {
      p.collision_time = d.t + tw;
      p.partner = d.vy < 0 ? kWallLow : kWallHigh;
    }
  }
  const int ix = d.ix, iy = d.iy;
  if (ix >= 1 && ix < cells_.nx() - 1 && iy >= 1 && iy < cells_.ny() - 1) {
    // Away from every edge (nearly all scans): no image shifts, and the disk itself left out, so
    // that fewer lanes hold the others. Here rather than in scan_neighbourhood, whose edge
    // cases made it save and restore a dozen registers around every scan.
    test_candidates(i, cells_.members_around(ix, iy, d.slot, batch_.id()),
                    PairBatch::kInteriorScanLanes, false, p);
  } else {
    scan_neighbourhood<-1, 1, -1, 1>(i, ix, iy, p);
  }
  predict_crossing(i, p);
}

void Simulation::schedule(int i) {
  const Pending& p = pending_[i];
  queue_.update(i, std::min(p.collision_time, p.crossing_time));
}

void Simulation::reschedule_top(int i) {
  const Pending& p = pending_[i];
  queue_.update_top(i, std::min(p.collision_time, p.crossing_time));
}

void Simulation::snapshot(Snapshot& out) const {
  const int n = size();
  out.time = time_;
  out.length = config_.length;
  out.width = config_.width;
  out.x.resize(n);
  out.y.resize(n);
  out.vx.resize(n);
  out.vy.resize(n);
  const double offset = reduced_frame_offset(time_);
  for (int i = 0; i < n; ++i) {
    const DiskState d = lab_state(i, time_, offset);
    const int id = pending_[i].id;
    out.x[id] = d.x;
    out.y[id] = d.y;
    out.vx[id] = d.vx;
    out.vy[id] = d.vy;
  }
}

double Simulation::kinetic_energy() const {
  const double g = config_.gravity;
  double e = 0;
  for (int id = 0; id < size(); ++id) {  // in the users' order, as in follow_mean_flow
    const Disk& d = disks_[index_of_[id]];
    const double vx = (d.vx + g * (time_ - d.t)) + frame_v_;
    e += vx * vx + d.vy * d.vy;
  }
  return 0.5 * e;
}

void Simulation::images(std::vector<std::int32_t>& image_x,
                        std::vector<std::int32_t>& image_y) const {
  const int n = size();
  const double L = config_.length;
  const double offset = reduced_frame_offset(time_);
  // The whole frame offset is frame_wraps_ L + frame_offset(t); the reduced one lost a whole
  // number of L besides, found here once for all disks.
  const std::int64_t offset_wraps = frame_wraps_ + std::llround((frame_offset(time_) - offset) / L);
  image_x.resize(n);
  image_y.resize(n);
  for (int k = 0; k < n; ++k) {
    // The unreduced state (frame position in its cell plus the reduced offset) against the
    // wrapped one that snapshot gives: they differ by a whole number of L (0, 1 or 2) and of W.
    const DiskState raw = unwrapped_state(k, time_, offset), lab = wrapped(raw);
    const int id = pending_[k].id;
    image_x[id] = std::int32_t(wraps_[k].x + offset_wraps + std::llround((raw.x - lab.x) / L));
    image_y[id] = std::int32_t(wraps_[k].y + std::llround((raw.y - lab.y) / config_.width));
  }
}

// Versions and what each changed: docs/file-format.md#format-versions.
static constexpr std::uint32_t kStateVersion = 6;

void Simulation::save(std::ostream& out) const {
  ArchiveWriter w(out);
  w.tag("GPFSTATE");
  w.put(kStateVersion);
  w.put(static_cast<std::uint32_t>(sizeof(Disk))),
      w.put(static_cast<std::uint32_t>(sizeof(Pending)));
  w.put(config_), w.put(lo_), w.put(hi_), w.put(time_);
  w.put(disks_), w.put(pending_), w.put(next_sort_crossings_);
  cells_.save(w);
  queue_.save(w);
  w.put(counters_);
  w.put(frame_v_), w.put(frame_x_), w.put(frame_t_), w.put(frame_wraps_);
  w.put(wraps_), w.put(events_to_frame_check_);
  w.tag("GPFSTEND");
  if (!w.good()) throw std::runtime_error("checkpoint: write failed");
}

Simulation Simulation::load(std::istream& in) {
  ArchiveReader r(in);
  r.expect("GPFSTATE");
  std::uint32_t version = 0, disk_size = 0, pending_size = 0;
  r.get(version), r.get(disk_size), r.get(pending_size);
  if (version != kStateVersion || disk_size != sizeof(Disk) || pending_size != sizeof(Pending))
    throw std::runtime_error("checkpoint: written by another version of gpf");
  Simulation s;
  r.get(s.config_), r.get(s.lo_), r.get(s.hi_), r.get(s.time_);
  r.get(s.disks_), r.get(s.pending_), r.get(s.next_sort_crossings_);
  s.cells_.load(r);
  s.queue_.load(r);
  r.get(s.counters_);
  r.get(s.frame_v_), r.get(s.frame_x_), r.get(s.frame_t_), r.get(s.frame_wraps_);
  r.get(s.wraps_), r.get(s.events_to_frame_check_);
  r.expect("GPFSTEND");
  s.reserve_scratch();  // scratch, not state
  if (s.disks_.size() != static_cast<std::size_t>(s.config_.particles) ||
      s.pending_.size() != s.disks_.size() || s.queue_.size() != s.size() ||
      s.wraps_.size() != s.disks_.size() || s.events_to_frame_check_ == 0)
    throw std::runtime_error("checkpoint: inconsistent sizes");
  s.index_of_.assign(s.size(), -1);
  for (int k = 0; k < s.size(); ++k) {
    const int id = s.pending_[k].id;
    if (id < 0 || id >= s.size() || s.index_of_[id] >= 0)
      throw std::runtime_error("checkpoint: storage order is not a permutation");
    s.index_of_[id] = k;
  }
  // Each disk where its cell lists it, and each partner a disk or a wall: the event loop trusts
  // both without a check (a slot out of range would be written through).
  const CellGrid& g = s.cells_;
  for (int k = 0; k < s.size(); ++k) {
    const Disk& d = s.disks_[k];
    const int partner = s.pending_[k].partner;
    const bool in_grid = d.ix >= 0 && d.ix < g.nx() && d.iy >= 0 && d.iy < g.ny();
    const int cell = in_grid ? g.index(d.ix, d.iy) : 0;
    if (!in_grid || d.slot < 0 || d.slot >= g.count(cell) || g.members(cell)[d.slot] != k ||
        partner < kWallHigh || partner >= s.size())
      throw std::runtime_error("checkpoint: disks and cells disagree");
  }
  return s;
}

}  // namespace gpf
