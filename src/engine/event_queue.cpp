#include "engine/event_queue.hpp"

#include "engine/archive.hpp"

#include <algorithm>

namespace gpf {

// Wanted events per bucket: few enough that the heap stays in L1, enough that bucket
// advances are rare compared with events.
static constexpr double kEventsPerBucket = 32;

void EventQueue::reset(int n) {
  time_.assign(n, kInf);
  where_.assign(n, kOverflow);
  hpos_.assign(n, -1);
  next_.assign(n, -1);
  prev_.assign(n, -1);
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
  next_[id] = h;
  prev_[id] = -1;
  if (h >= 0) prev_[h] = id;
  head_[slot] = id;
  where_[id] = slot == slots_ ? kOverflow : slot;
  if (slot != slots_) ++in_ring_;
}

void EventQueue::link(int id) {
  const std::int64_t k = bucket_of(time_[id]);
  if (k <= current_) {
    heap_push(id);
  } else if (k - current_ < slots_) {
    list_push(static_cast<int>(k % slots_), id);
  } else {
    list_push(slots_, id);
  }
}

void EventQueue::unlink(int id) {
  const int w = where_[id];
  if (w == kInHeap) {
    heap_remove(hpos_[id]);
    return;
  }
  const int slot = w == kOverflow ? slots_ : w;
  const int n = next_[id], p = prev_[id];
  if (p >= 0)
    next_[p] = n;
  else
    head_[slot] = n;
  if (n >= 0) prev_[n] = p;
  if (w != kOverflow) --in_ring_;
}

void EventQueue::redistribute_overflow() {
  int id = head_[slots_];
  head_[slots_] = -1;
  while (id >= 0) {
    const int next = next_[id];
    link(id);
    id = next;
  }
}

void EventQueue::refill() {
  while (heap_.empty()) {
    if (in_ring_ == 0) {
      // Nothing in the ring: jump straight to the earliest overflow event, if any.
      double earliest = kInf;
      for (int id = head_[slots_]; id >= 0; id = next_[id])
        earliest = std::min(earliest, time_[id]);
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
      const int next = next_[id];
      --in_ring_;
      heap_push(id);
      id = next;
    }
    events_in_cycle_ += static_cast<std::int64_t>(heap_.size());
    // Once per ring revolution, check that buckets hold about the wanted number of events.
    if (popped_in_cycle_ >= slots_ && !heap_.empty()) {
      const double per_bucket = static_cast<double>(events_in_cycle_) / popped_in_cycle_;
      if (per_bucket > 4 * kEventsPerBucket || per_bucket < 0.25 * kEventsPerBucket)
        retune(time_[heap_[0]]);
      popped_in_cycle_ = events_in_cycle_ = 0;
    }
  }
}

void EventQueue::retune(double now) {
  // Global event rate from the pending times: each id's wait is roughly exponential with mean
  // tau, so R = N / tau = N ln 2 / median(wait). The median shrugs off imminent outliers.
  std::vector<double> waits;
  waits.reserve(time_.size());
  for (double t : time_)
    if (t < kInf) waits.push_back(std::max(t - now, 0.0));
  double rate = 1;
  if (!waits.empty()) {
    auto mid = waits.begin() + waits.size() / 2;
    std::nth_element(waits.begin(), mid, waits.end());
    rate = *mid > 0 ? waits.size() * 0.6931471805599453 / *mid : 1e300;
  }
  std::vector<int> all;
  all.reserve(time_.size());
  for (int id : heap_) all.push_back(id);
  for (int s = 0; s <= slots_; ++s)
    for (int id = head_[s]; id >= 0; id = next_[id]) all.push_back(id);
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
  where_[id] = kInHeap;
  heap_.push_back(id);
  hpos_[id] = static_cast<int>(heap_.size()) - 1;
  sift_up(hpos_[id]);
}

void EventQueue::heap_remove(int pos) {
  const int last = heap_.back();
  heap_.pop_back();
  if (pos == static_cast<int>(heap_.size())) return;
  heap_[pos] = last;
  hpos_[last] = pos;
  sift_up(pos);
  sift_down(hpos_[last]);
}

void EventQueue::sift_up(int pos) {
  const int id = heap_[pos];
  const double t = time_[id];
  while (pos > 0) {
    const int parent = (pos - 1) >> 1;
    if (!(t < time_[heap_[parent]])) break;
    heap_[pos] = heap_[parent];
    hpos_[heap_[pos]] = pos;
    pos = parent;
  }
  heap_[pos] = id;
  hpos_[id] = pos;
}

void EventQueue::sift_down(int pos) {
  const int id = heap_[pos];
  const double t = time_[id];
  const int n = static_cast<int>(heap_.size());
  for (;;) {
    int child = 2 * pos + 1;
    if (child >= n) break;
    if (child + 1 < n && time_[heap_[child + 1]] < time_[heap_[child]]) ++child;
    if (!(time_[heap_[child]] < t)) break;
    heap_[pos] = heap_[child];
    hpos_[heap_[pos]] = pos;
    pos = child;
  }
  heap_[pos] = id;
  hpos_[id] = pos;
}

void EventQueue::save(ArchiveWriter& out) const {
  out.tag("EVQUEUE ");
  out.put(time_), out.put(where_), out.put(hpos_), out.put(next_), out.put(prev_);
  out.put(head_), out.put(heap_);
  out.put(slots_), out.put(current_), out.put(in_ring_), out.put(inv_width_);
  out.put(popped_in_cycle_), out.put(events_in_cycle_), out.put(updates_since_retune_);
}

void EventQueue::load(ArchiveReader& in) {
  in.expect("EVQUEUE ");
  in.get(time_), in.get(where_), in.get(hpos_), in.get(next_), in.get(prev_);
  in.get(head_), in.get(heap_);
  in.get(slots_), in.get(current_), in.get(in_ring_), in.get(inv_width_);
  in.get(popped_in_cycle_), in.get(events_in_cycle_), in.get(updates_since_retune_);
}

}  // namespace gpf
