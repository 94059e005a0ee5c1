#pragma once
// One pending event per particle in a calendar queue (Paul, J. Comput. Phys. 221, 615, 2007):
// events of the current time bucket sit in a small binary heap, later ones in unsorted bucket
// lists, the far future in an overflow list. Updates cost O(1) on average and touch little
// memory, which is what keeps a million-disk run from stalling on cache misses in a big heap.
#include <cmath>
#include <cstdint>
#include <vector>

namespace gpf {

class EventQueue {
 public:
  explicit EventQueue(int n = 0) { reset(n); }

  // All n ids pending at time +inf.
  void reset(int n);
  int size() const { return static_cast<int>(node_.size()); }

  // The id with the earliest time (ties: any, but always the same for the same history).
  int top() {
    if (heap_.empty()) refill();
    return heap_.empty() ? 0 : heap_[0];
  }
  double top_time() {
    if (heap_.empty()) refill();
    return heap_.empty() ? kInf : node_[heap_[0]].time;
  }
  double time_of(int id) const { return node_[id].time; }
  // The ids most likely to come next after top(): the children of the heap root (-1 if none).
  int runner_up(int k) const {
    return static_cast<std::size_t>(k + 1) < heap_.size() ? heap_[k + 1] : -1;
  }
  std::size_t memory_bytes() const {
    return node_.capacity() * sizeof(Node) + (head_.capacity() + heap_.capacity()) * sizeof(int);
  }

  void update(int id, double time) {
    unlink(id);
    node_[id].time = time;
    link(id);
    // A bucket far too wide piles events into the heap: re-measure, at most once per N updates.
    if (heap_.size() > kMaxHeap && ++updates_since_retune_ > size()) retune(node_[heap_[0]].time);
  }
  // Re-measures the bucket width from the pending times (after a bulk of updates).
  void retune_now() {
    if (!heap_.empty() || in_ring_ > 0 || size() > 0) retune(top_time_unchecked());
  }

  // Id p becomes new_of[p], with every list and the heap kept as they are.
  void renumber(const std::vector<int>& new_of);

  void save(class ArchiveWriter& out) const;
  void load(class ArchiveReader& in);

 private:
  static constexpr double kInf = __builtin_inf();
  static constexpr int kInHeap = -1, kOverflow = -2;
  static constexpr std::size_t kMaxHeap = 256;
  double top_time_unchecked() const {
    double t = kInf;
    for (const Node& n : node_) t = n.time < t ? n.time : t;
    return t;
  }

  std::int64_t bucket_of(double t) const {
    const double k = std::floor(t * inv_width_);
    return k < 9.0e18 ? static_cast<std::int64_t>(k) : INT64_MAX;
  }
  void link(int id);
  void unlink(int id);
  void refill();  // advance to the next non-empty bucket
  void redistribute_overflow();
  void retune(double now);  // new bucket width from the observed event rate
  void heap_push(int id);
  void heap_remove(int pos);
  void sift_up(int pos);
  void sift_down(int pos);
  void list_push(int slot, int id);

  // Everything the queue keeps per id in one 24-byte record: an update then misses the cache
  // once for the id (and once per list neighbour) instead of once per array.
  struct Node {
    double time;
    int where;  // kInHeap, kOverflow, or a ring slot
    int hpos;   // position in heap_ when there
    int next, prev;
  };
  std::vector<Node> node_;
  std::vector<int> head_;  // ring slots, then the overflow list at index slots_
  std::vector<int> heap_;
  int slots_ = 1;
  std::int64_t current_ = 0;  // absolute bucket whose events are in the heap
  std::int64_t in_ring_ = 0;
  double inv_width_ = 1;
  std::int64_t popped_in_cycle_ = 0;  // buckets advanced since the last retune
  std::int64_t events_in_cycle_ = 0;
  int updates_since_retune_ = 0;
};

}  // namespace gpf
