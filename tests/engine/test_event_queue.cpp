#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <random>
#include <set>
#include <sstream>
#include <utility>
#include <vector>

#include "engine/archive.hpp"
#include "engine/event_queue.hpp"

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Random event times of the kinds a run produces, and some it should survive: mostly soon after
// `now`, some far, some astronomically far, some infinite (no event), many exactly equal
// (quantised, or the current top time itself), a few in the past. The mix changes by phase so
// that the bucket width has to follow: phase 1 is equal times only, phase 2 mostly infinite,
// phase 3 huge jumps.
class TimeSource {
 public:
  explicit TimeSource(std::uint64_t seed) : rng_(seed) {}
  double next(double now, int phase) {
    const double u = uni_(rng_);
    if (!(now < kInf)) now = 0;
    if (phase == 1) return u < 0.9 ? 7.0 : now + std::floor(4 * uni_(rng_));
    if (phase == 2 && u < 0.8) return kInf;
    if (phase == 3 && u < 0.3) return now + 1e12 * uni_(rng_);
    if (u < 0.70) return now + exp_(rng_);
    if (u < 0.80) return now + 0.25 * std::floor(8 * uni_(rng_));  // ties between ids
    if (u < 0.84) return now;                                      // a tie with the top itself
    if (u < 0.90) return now + 1e4 * uni_(rng_);
    if (u < 0.92) return uni_(rng_) < 0.5 ? 1e300 : std::numeric_limits<double>::max();
    if (u < 0.97) return kInf;
    return now * uni_(rng_);  // in the past of the top: not in a run, but must still work
  }
  std::mt19937_64& rng() { return rng_; }

 private:
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> uni_{0, 1};
  std::exponential_distribution<double> exp_{1.0};
};

// One step of a run-like history: half the time the top is handled and rescheduled, otherwise
// a random id (a collision partner) is.
int pick(gpf::EventQueue& q, std::mt19937_64& rng, int n) {
  if (rng() % 2 == 0 && q.top_time() < kInf) return q.top();
  return static_cast<int>(rng() % n);
}

int phase_of(int step) {
  return (step / 20000) % 4;
}

}  // namespace

TEST(EventQueue, MatchesAReferenceUnderLongRandomHistories) {
  const int n = 2000;
  gpf::EventQueue q(n);
  std::set<std::pair<double, int>> ref;  // (time, id) of the ids with a finite time
  std::vector<double> time(n, kInf);
  TimeSource source(5);
  for (int step = 0; step < 400000; ++step) {
    const int i = pick(q, source.rng(), n);
    const double v = source.next(q.top_time(), phase_of(step));
    if (time[i] < kInf) ref.erase({time[i], i});
    time[i] = v;
    if (v < kInf) ref.insert({v, i});
    q.update(i, v);
    if (step % 50000 == 49999) q.retune_now();
    // Times are stored and handed back unchanged, so all comparisons are exact.
    const double earliest = ref.empty() ? kInf : ref.begin()->first;
    ASSERT_EQ(q.top_time(), earliest) << "step " << step;
    if (earliest < kInf) {
      ASSERT_EQ(time[q.top()], earliest) << "step " << step;
    }
    ASSERT_EQ(q.time_of(i), v);
  }
}

// The pattern of a run, steady enough that the bucket width is rarely re-measured: events
// beyond the ring (the tail of the exponential waits) must come back from the overflow in time,
// also when they land in the bucket just being taken into the heap.
TEST(EventQueue, MatchesAReferenceInARunLikeHistory) {
  // With a partner half the time (a mix of collisions and crossings), overflow entries land in
  // the bucket being taken into the heap every ~3e4 steps at this size (seeds 1-9 measured with
  // a queue that lost them).
  const int n = 1000;
  gpf::EventQueue q(n);
  std::set<std::pair<double, int>> ref;
  std::vector<double> time(n, kInf);
  std::mt19937_64 rng(9);
  std::exponential_distribution<double> wait(1.0);
  auto set = [&](int i, double v, bool top = false) {
    if (time[i] < kInf) ref.erase({time[i], i});
    ref.insert({time[i] = v, i});
    top ? q.update_top(i, v) : q.update(i, v);
  };
  for (int i = 0; i < n; ++i) set(i, wait(rng));
  q.retune_now();
  for (int step = 0; step < 300000; ++step) {
    const double now = q.top_time();
    ASSERT_EQ(now, ref.begin()->first) << "step " << step;
    ASSERT_EQ(time[q.top()], now) << "step " << step;
    set(q.top(), now + wait(rng), true);
    if (rng() % 2)
      set(static_cast<int>(rng() % n), now + wait(rng));  // the partner's old entry dies
  }
}

TEST(EventQueue, HandsOutEveryIdOfOneEqualTimeOnce) {
  const int n = 5000;
  gpf::EventQueue q(n);
  for (int i = 0; i < n; ++i) q.update(i, 3.5);
  q.retune_now();  // a median wait of 0: the widest bucket rate must still work
  std::vector<bool> seen(n, false);
  for (int k = 0; k < n; ++k) {
    ASSERT_EQ(q.top_time(), 3.5);
    const int i = q.top();
    ASSERT_FALSE(seen[i]);
    seen[i] = true;
    q.update_top(i, kInf);  // handled, and no event after it
  }
  EXPECT_EQ(q.top_time(), kInf);
}

// Feeds q a run-like history with many exact ties, so that the order of tops depends on the
// order of entries inside the heap and the buckets, not just on the times. `map` renames ids.
static void feed(gpf::EventQueue& q, std::uint64_t seed, int steps, int n,
                 std::vector<int>* tops = nullptr, const std::vector<int>* map = nullptr) {
  TimeSource source(seed);
  std::mt19937_64 ids(seed + 1);
  for (int step = 0; step < steps; ++step) {
    const double now = q.top_time();
    const bool handle_top = ids() % 2 == 0 && now < kInf;
    const int r = static_cast<int>(ids() % n);
    const int i = handle_top ? q.top() : (map ? (*map)[r] : r);
    if (tops) tops->push_back(handle_top ? i : -1), tops->push_back(q.runner_up(0));
    const double next = source.next(now, step % 7 == 0 ? 1 : 0);
    handle_top ? q.update_top(i, next) : q.update(i, next);
  }
}

TEST(EventQueue, SaveAndLoadContinueExactly) {
  const int n = 3000;
  gpf::EventQueue a(n), twin(n);
  feed(a, 11, 60000, n);
  feed(twin, 11, 60000, n);
  std::stringstream buffer;
  gpf::ArchiveWriter w(buffer);
  a.save(w);
  gpf::EventQueue b;
  gpf::ArchiveReader r(buffer);
  b.load(r);
  EXPECT_EQ(b.size(), n);
  std::vector<int> tops_a, tops_b, tops_twin;
  feed(a, 12, 60000, n, &tops_a);
  feed(b, 12, 60000, n, &tops_b);
  feed(twin, 12, 60000, n, &tops_twin);
  EXPECT_EQ(tops_a, tops_twin);  // the same history gives the same tops
  EXPECT_EQ(tops_a, tops_b);     // and so does a saved and reloaded queue
  EXPECT_EQ(a.top_time(), b.top_time());
}

TEST(EventQueue, LoadRefusesAnInconsistentQueue) {
  gpf::EventQueue a(100);
  feed(a, 3, 1000, 100);
  std::stringstream buffer;
  gpf::ArchiveWriter w(buffer);
  a.save(w);
  std::string bytes = buffer.str();
  // Layout: tag (8 bytes), record count (8), 100 records of 16, heap length (8), heap entries
  // {time (8), id (4), stamp (4)}. An id out of range in the first heap entry must be refused.
  const std::size_t heap_at = 8 + 8 + 100 * 16;
  std::uint64_t heap_length = 0;
  std::memcpy(&heap_length, bytes.data() + heap_at, 8);
  ASSERT_GT(heap_length, 0u);
  const std::int32_t foreign = 100;
  std::memcpy(bytes.data() + heap_at + 8 + 8, &foreign, 4);
  std::stringstream bad(bytes);
  gpf::ArchiveReader r(bad);
  gpf::EventQueue b;
  EXPECT_THROW(b.load(r), std::runtime_error);
}

TEST(EventQueue, RenumberKeepsTheOrderOfTops) {
  const int n = 3000;
  gpf::EventQueue a(n), b(n);
  feed(a, 21, 50000, n);
  feed(b, 21, 50000, n);
  std::vector<int> new_of(n);
  std::iota(new_of.begin(), new_of.end(), 0);
  std::shuffle(new_of.begin(), new_of.end(), std::mt19937_64(4));
  b.renumber(new_of);
  std::vector<int> tops_a, tops_b;
  feed(a, 22, 50000, n, &tops_a);
  feed(b, 22, 50000, n, &tops_b, &new_of);
  ASSERT_EQ(tops_a.size(), tops_b.size());
  for (std::size_t k = 0; k < tops_a.size(); ++k)
    ASSERT_EQ(tops_a[k] < 0 ? -1 : new_of[tops_a[k]], tops_b[k]) << "step " << k / 2;
  for (int id = 0; id < n; ++id) ASSERT_EQ(a.time_of(id), b.time_of(new_of[id]));
}

// The queue's memory for n ids, from its design: at most 3n + 4097 entries stored (n live, the
// rest dead: a rebuild drops them past 2n + 4096); each of heap, overflow and the bucket
// scratch holds at most that many 16-byte entries and the chunk pool (128-byte chunks of 7, and
// a 4-byte free-list slot each) a seventh of them plus one chunk per bucket (from 16384 ids on,
// n/32 buckets rounded up to a power of two: at most n/16); vectors may have twice the capacity
// they use; plus 17 bytes per id and 4 per bucket.
static double memory_bound(int n) {
  const double stored = 3.0 * n + 4097, buckets = std::max(16, n / 16);
  const double chunks = stored / 7 + buckets + 1;
  return 17.0 * n + 2 * (3 * 16 * stored + 132 * chunks) + 4 * buckets;
}

TEST(EventQueue, MemoryStaysBoundedWhateverTheHistory) {
  const int n = 20000;
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> uni(0, 1);
  // Worst case for lazy deletion: time never advances, every update goes far ahead (the
  // overflow, which only drains as time passes), so every update leaves a dead entry behind.
  // Without the rebuild, 3e6 updates would hold 48 MB of entries: ten times the bound.
  gpf::EventQueue far(n);
  for (int i = 0; i < n; ++i) far.update(i, uni(rng));
  far.retune_now();
  for (int k = 0; k < 3000000; ++k) far.update(static_cast<int>(rng() % n), 1e9 * (1 + uni(rng)));
  EXPECT_LT(far.memory_bytes(), memory_bound(n));
  EXPECT_LT(far.top_time(), 1e9 * 2);
  // A run-like history: the top and a random partner rescheduled each step.
  gpf::EventQueue run(n);
  for (int i = 0; i < n; ++i) run.update(i, uni(rng));
  run.retune_now();
  std::exponential_distribution<double> wait(1.0);
  for (int k = 0; k < 1000000; ++k) {
    const double now = run.top_time();
    run.update_top(run.top(), now + wait(rng));
    run.update(static_cast<int>(rng() % n), now + wait(rng));
  }
  EXPECT_LT(run.memory_bytes(), memory_bound(n));
}
