#include "engine/event_queue.hpp"

#include "engine/archive.hpp"

#include <algorithm>

namespace gpf {

// Wanted events per bucket: few enough that the heap stays in L1, enough that bucket
// advances are rare compared with events.
static constexpr double kEventsPerBucket = 32;

void EventQueue::reset(int n) {
  node_.assign(n, Node{kInf, kOverflow, -1, -1, -1});
  slots_ = std::max(16, n / 8);
  head_.assign(slots_ + 1, -1);
  heap_.clear();
  heap_.reserve(64);
  current_ = 0;
  in_ring_ = 0;
  inv_width_ = 1;
  popped_in_cycle_ = events_in_cycle_ = 0;
  for (int i = 0; i < n; ++i) list_push(slots_, i);
}

void EventQueue::list_push(int slot, int id) {
  const int h = head_[slot];
  node_[id].next = h;
  node_[id].prev = -1;
  if (h >= 0) node_[h].prev = id;
  head_[slot] = id;
  node_[id].where = slot == slots_ ? kOverflow : slot;
  if (slot != slots_) ++in_ring_;
}

void EventQueue::link(int id) {
  const std::int64_t k = bucket_of(node_[id].time);
  if (k <= current_) {
    heap_push(id);
  } else if (k - current_ < slots_) {
    list_push(static_cast<int>(k % slots_), id);
  } else {
    list_push(slots_, id);
  }
}

void EventQueue::unlink(int id) {
  const int w = node_[id].where;
  if (w == kInHeap) {
    heap_remove(node_[id].hpos);
    return;
  }
  const int slot = w == kOverflow ? slots_ : w;
  const int n = node_[id].next, p = node_[id].prev;
  if (p >= 0)
    node_[p].next = n;
  else
    head_[slot] = n;
  if (n >= 0) node_[n].prev = p;
  if (w != kOverflow) --in_ring_;
}

void EventQueue::redistribute_overflow() {
  int id = head_[slots_];
  head_[slots_] = -1;
  while (id >= 0) {
    const int next = node_[id].next;
    link(id);
    id = next;
  }
}

void EventQueue::refill() {
  while (heap_.empty()) {
    if (in_ring_ == 0) {
      // Nothing in the ring: jump straight to the earliest overflow event, if any.
      double earliest = kInf;
      for (int id = head_[slots_]; id >= 0; id = node_[id].next)
        earliest = std::min(earliest, node_[id].time);
      if (earliest == kInf) return;
      retune(earliest);
      continue;
    }
    ++current_;
    ++popped_in_cycle_;
    if (current_ % slots_ == 0) redistribute_overflow();
    const int slot = static_cast<int>(current_ % slots_);
    int id = head_[slot];
    head_[slot] = -1;
    while (id >= 0) {
      const int next = node_[id].next;
      --in_ring_;
      heap_push(id);
      id = next;
    }
    events_in_cycle_ += static_cast<std::int64_t>(heap_.size());
    // Once per ring revolution, check that buckets hold about the wanted number of events.
    if (popped_in_cycle_ >= slots_ && !heap_.empty()) {
      const double per_bucket = static_cast<double>(events_in_cycle_) / popped_in_cycle_;
      if (per_bucket > 4 * kEventsPerBucket || per_bucket < 0.25 * kEventsPerBucket)
        retune(node_[heap_[0]].time);
      popped_in_cycle_ = events_in_cycle_ = 0;
    }
  }
}

void EventQueue::retune(double now) {
  // Global event rate from the pending times: each id's wait is roughly exponential with mean
  // tau, so R = N / tau = N ln 2 / median(wait). The median shrugs off imminent outliers.
  std::vector<double> waits;
  waits.reserve(node_.size());
  for (const Node& n : node_)
    if (n.time < kInf) waits.push_back(std::max(n.time - now, 0.0));
  double rate = 1;
  if (!waits.empty()) {
    auto mid = waits.begin() + waits.size() / 2;
    std::nth_element(waits.begin(), mid, waits.end());
    rate = *mid > 0 ? waits.size() * 0.6931471805599453 / *mid : 1e300;
  }
  std::vector<int> all;
  all.reserve(node_.size());
  for (int id : heap_) all.push_back(id);
  for (int s = 0; s <= slots_; ++s)
    for (int id = head_[s]; id >= 0; id = node_[id].next) all.push_back(id);
  std::sort(all.begin(), all.end());  // re-insertion order must not depend on the old layout
  heap_.clear();
  std::fill(head_.begin(), head_.end(), -1);
  in_ring_ = 0;
  inv_width_ = std::max(rate / kEventsPerBucket, 1e-300);
  if (!(inv_width_ < 1e300)) inv_width_ = 1e300;
  current_ = bucket_of(now);
  popped_in_cycle_ = events_in_cycle_ = 0;
  updates_since_retune_ = 0;
  for (int id : all) link(id);
}

void EventQueue::heap_push(int id) {
  node_[id].where = kInHeap;
  heap_.push_back(id);
  node_[id].hpos = static_cast<int>(heap_.size()) - 1;
  sift_up(node_[id].hpos);
}

void EventQueue::heap_remove(int pos) {
  const int last = heap_.back();
  heap_.pop_back();
  if (pos == static_cast<int>(heap_.size())) return;
  heap_[pos] = last;
  node_[last].hpos = pos;
  sift_up(pos);
  sift_down(node_[last].hpos);
}

void EventQueue::sift_up(int pos) {
  const int id = heap_[pos];
  const double t = node_[id].time;
  while (pos > 0) {
    const int parent = (pos - 1) >> 1;
    if (!(t < node_[heap_[parent]].time)) break;
    heap_[pos] = heap_[parent];
    node_[heap_[pos]].hpos = pos;
    pos = parent;
  }
  heap_[pos] = id;
  node_[id].hpos = pos;
}

void EventQueue::sift_down(int pos) {
  const int id = heap_[pos];
  const double t = node_[id].time;
  const int n = static_cast<int>(heap_.size());
  for (;;) {
    int child = 2 * pos + 1;
    if (child >= n) break;
    // The smaller child by a select: which one it is is a coin toss for the branch predictor.
    const int right = child + 1 < n ? child + 1 : child;
    child += node_[heap_[right]].time < node_[heap_[child]].time;
    if (!(node_[heap_[child]].time < t)) break;
    heap_[pos] = heap_[child];
    node_[heap_[pos]].hpos = pos;
    pos = child;
  }
  heap_[pos] = id;
  node_[id].hpos = pos;
}

void EventQueue::renumber(const std::vector<int>& new_of) {
  auto map = [&](int id) { return id >= 0 ? new_of[id] : id; };
  std::vector<Node> node(node_.size());
  for (std::size_t id = 0; id < node_.size(); ++id) {
    Node n = node_[id];
    n.next = map(n.next);
    n.prev = map(n.prev);
    node[new_of[id]] = n;
  }
  node_.swap(node);
  for (int& id : heap_) id = new_of[id];
  for (int& id : head_) id = map(id);
}

void EventQueue::save(ArchiveWriter& out) const {
  out.tag("EVQUEUE ");
  out.put(node_), out.put(head_), out.put(heap_);
  out.put(slots_), out.put(current_), out.put(in_ring_), out.put(inv_width_);
  out.put(popped_in_cycle_), out.put(events_in_cycle_), out.put(updates_since_retune_);
}

void EventQueue::load(ArchiveReader& in) {
  in.expect("EVQUEUE ");
  in.get(node_), in.get(head_), in.get(heap_);
  in.get(slots_), in.get(current_), in.get(in_ring_), in.get(inv_width_);
  in.get(popped_in_cycle_), in.get(events_in_cycle_), in.get(updates_since_retune_);
}

}  // namespace gpf
