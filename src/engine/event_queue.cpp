#include "engine/event_queue.hpp"

#include "engine/archive.hpp"

#include <algorithm>
#include <bit>
#include <stdexcept>

namespace gpf {

// Wanted events per bucket: few enough that the heap stays small, enough that the buckets
// receiving appends are few (their tails then stay in cache: at 32 per bucket, the tails of a
// million-disk run spread over four times as many lines and appends missed twice as often).
// A queue that fits in cache anyway runs faster with the smaller heap of 32 (the paper's
// channel, N = 900: 4 % faster).
static double events_per_bucket(int n) {
  return n >= 16384 ? 128 : 32;
}
// Dead entries allowed before a rebuild drops them all: per id, plus a constant for tiny
// queues. Measured: a periodic box at nu = 0.7 holds 0.3-0.7 dead entries per id (about one
// per pair collision, each waiting some event times to surface), the paper's channel at
// nu = 0.56 0.1-1.2, so a rebuild is a safety net that only a pathological history (updates
// far into the future while time stands still) meets.
static constexpr std::int64_t kDeadPerId = 2, kDeadSlack = 4096;
// A dead entry is younger than the last rebuild; rebuilding at least every 2^31 updates keeps
// every dead entry's 32-bit stamp less than a full turn behind its id's stamp.
static constexpr std::int64_t kStampPeriod = std::int64_t(1) << 31;
// How far ahead a loop over entries prefetches their ids' records.
static constexpr std::size_t kPrefetchAhead = 16;

void EventQueue::reset(int n) {
  rec_.assign(n, Record{kInf, 0, 0});
  hint_.assign(n, 0);
  // A ring that spans about 4 mean event times of one id.
  slots_ = static_cast<int>(std::bit_ceil(
      static_cast<unsigned>(std::max(16, static_cast<int>(4 * n / events_per_bucket(n))))));
  heap_.clear();
  overflow_.clear();
  pool_.assign(1, Chunk{});  // chunk 0 is the "no chunk" link
  walk_ = 0;
  free_.clear();
  tail_.assign(slots_, 0);
  scratch_.clear();
  current_ = 0;
  in_ring_ = 0;
  inv_width_ = 1;
  popped_in_cycle_ = events_in_cycle_ = 0;
  updates_since_retune_ = 0;
  stored_ = finite_ = 0;
  until_rebuild_ = kStampPeriod;
  set_limits();
}

std::size_t EventQueue::memory_bytes() const {
  return rec_.capacity() * sizeof(Record) + hint_.capacity() +
         (heap_.capacity() + overflow_.capacity() + scratch_.capacity()) * sizeof(Entry) +
         pool_.capacity() * sizeof(Chunk) +
         (free_.capacity() + tail_.capacity()) * sizeof(std::uint32_t);
}

EventQueue::Entry EventQueue::restamp(int id, double time) {
  Record& r = rec_[id];
  finite_ += (time < kInf) - (r.time < kInf);
  r.time = time;
  ++r.stamp;  // the old entry, wherever it is, is dead from now on
  hint_[id] = static_cast<std::uint8_t>(r.stamp);
  return {time, id, r.stamp};
}

void EventQueue::update(int id, double time) {
  const Entry e = restamp(id, time);
  if (time < kInf) ++stored_, place(e);  // an id with no event has no entry at all
  check_limits();
}

void EventQueue::update_top(int id, double time) {
  const Entry e = restamp(id, time);
  walk_step();  // once per event handled: far enough apart for each chunk to arrive
  const std::int64_t k = bucket_of(time);
  if (time < kInf && k <= current_) {
    heap_[0] = e;  // still the earliest bucket: reuse the root's place
    sift_down(0);
  } else {
    pop_root();
    if (time < kInf) ++stored_, place(e, k);
  }
  check_limits();
}

void EventQueue::check_limits() {
  // A bucket far too wide piles events into the heap: re-measure, at most once per N updates.
  // (A heap eight buckets' worth large.)
  if (heap_.size() > heap_limit_ && ++updates_since_retune_ > size()) retune(heap_[0].time);
  if (stored_ - finite_ > dead_limit_ || --until_rebuild_ <= 0) rebuild();
}

void EventQueue::set_limits() {
  heap_limit_ = static_cast<std::size_t>(8 * events_per_bucket(size()));
  dead_limit_ = kDeadPerId * size() + kDeadSlack;
}

void EventQueue::place_outside_ring(const Entry& e, std::int64_t k) {
  if (k <= current_)
    heap_push(e);
  else
    overflow_.push_back(e);
}

std::uint32_t EventQueue::chain_chunk(std::uint32_t tail) {
  std::uint32_t c;
  if (!free_.empty()) {
    c = free_.back();  // the most recently freed chunk, likely still in cache
    free_.pop_back();
  } else {
    c = static_cast<std::uint32_t>(pool_.size());
    // Grown by a quarter, not doubled: the pool is the queue's biggest array.
    if (pool_.size() == pool_.capacity()) pool_.reserve(pool_.size() + pool_.size() / 4 + 64);
    pool_.emplace_back();
  }
  pool_[c].slot[0].id = tail == 0 ? 0 : static_cast<std::int32_t>(tail / kChunkSlots - 1);
  return c * kChunkSlots + 1;
}

void EventQueue::take_bucket(std::uint32_t slot, std::vector<Entry>& out) {
  std::uint32_t p = tail_[slot];
  tail_[slot] = 0;
  while (p != 0) {
    const std::uint32_t c = (p - 1) / kChunkSlots, last = (p - 1) % kChunkSlots;
    const Chunk& chunk = pool_[c];
    for (std::uint32_t s = 1; s <= last; ++s) out.push_back(chunk.slot[s]);
    in_ring_ -= last;
    free_.push_back(c);
    const std::uint32_t prev = static_cast<std::uint32_t>(chunk.slot[0].id);
    p = prev == 0 ? 0 : (prev + 1) * kChunkSlots;
  }
}

void EventQueue::settle_slow() {
  for (;;) {
    while (!heap_.empty() && !live(heap_[0])) pop_root();
    if (!heap_.empty()) return;
    refill();
    if (heap_.empty()) return;
  }
}

void EventQueue::refill() {
  while (heap_.empty()) {
    if (in_ring_ == 0) {
      // Nothing in the ring: jump straight to the earliest live overflow event, if any.
      double earliest = kInf;
      for (const Entry& e : overflow_)
        if (live(e)) earliest = std::min(earliest, e.time);
      if (earliest == kInf) {
        stored_ -= static_cast<std::int64_t>(overflow_.size());  // all dead
        overflow_.clear();
        return;
      }
      retune(earliest);
      continue;
    }
    ++current_;
    ++popped_in_cycle_;
    if (slot_of(current_) == 0) redistribute_overflow();
    scratch_.clear();
    take_bucket(slot_of(current_), scratch_);
    // The hints of a million ids are beyond the caches: load them all at once first.
    for (const Entry& e : scratch_) __builtin_prefetch(&hint_[e.id]);
    const std::size_t kept = heap_.append_if(scratch_.data(), scratch_.data() + scratch_.size(),
                                             [&](const Entry& e) { return maybe_live(e); });
    stored_ -= static_cast<std::int64_t>(scratch_.size() - kept);
    // The stamp is checked again when an entry reaches the root: start loading them now, all
    // at once, so that the misses overlap.
    for (const Entry* e = heap_.end() - kept; e != heap_.end(); ++e)
      __builtin_prefetch(&rec_[e->id]);
    heapify();
    ++refills_;
    // The next bucket will be read in about a bucket's worth of events: walk its chain meanwhile.
    const std::uint32_t next = tail_[slot_of(current_ + 1)];
    walk_ = next == 0 ? 0 : (next - 1) / kChunkSlots;
    __builtin_prefetch(&pool_[walk_]);
    events_in_cycle_ += static_cast<std::int64_t>(heap_.size());
    // Once per ring revolution, check that buckets hold about the wanted number of events.
    if (popped_in_cycle_ >= slots_ && !heap_.empty()) {
      const double per_bucket = static_cast<double>(events_in_cycle_) / popped_in_cycle_;
      if (per_bucket > 4 * events_per_bucket(size()) ||
          per_bucket < 0.25 * events_per_bucket(size()))
        retune(heap_[0].time);
      popped_in_cycle_ = events_in_cycle_ = 0;
    }
  }
}

void EventQueue::redistribute_overflow() {
  std::vector<Entry> old;
  old.swap(overflow_);
  for (const Entry& e : old) {
    if (maybe_live(e))
      place(e);
    else
      --stored_;
  }
}

double EventQueue::earliest_pending() const {
  double t = kInf;
  for (const Record& r : rec_) t = r.time < t ? r.time : t;
  return t;
}

void EventQueue::collect_live(std::vector<Entry>& out) {
  // In the order the structure holds them, never by id, so that renumber() keeps behaviour.
  out.clear();
  out.reserve(static_cast<std::size_t>(stored_));
  out.insert(out.end(), heap_.begin(), heap_.end());
  for (std::int64_t k = 1; k <= slots_; ++k) take_bucket(slot_of(current_ + k), out);
  out.insert(out.end(), overflow_.begin(), overflow_.end());
  std::size_t kept = 0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (i + kPrefetchAhead < out.size()) __builtin_prefetch(&rec_[out[i + kPrefetchAhead].id]);
    if (live(out[i])) out[kept++] = out[i];
  }
  out.resize(kept);
  heap_.clear();
  overflow_.clear();
  pool_.resize(1);
  walk_ = 0;
  free_.clear();
  std::fill(tail_.begin(), tail_.end(), 0u);
  in_ring_ = 0;
  stored_ = static_cast<std::int64_t>(kept);
  until_rebuild_ = kStampPeriod;
}

void EventQueue::rebuild() {
  std::vector<Entry> all;
  collect_live(all);
  for (const Entry& e : all) place(e);
  heap_.release_slack();
}

void EventQueue::retune(double now) {
  // Global event rate from the pending times: each id's wait is roughly exponential with mean
  // tau, so R = N / tau = N ln 2 / median(wait). The median shrugs off imminent outliers.
  std::vector<double> waits;
  waits.reserve(rec_.size());
  for (const Record& r : rec_)
    if (r.time < kInf) waits.push_back(std::max(r.time - now, 0.0));
  double rate = 1;
  if (!waits.empty()) {
    auto mid = waits.begin() + waits.size() / 2;
    std::nth_element(waits.begin(), mid, waits.end());
    rate = *mid > 0 ? waits.size() * 0.6931471805599453 / *mid : 1e300;
  }
  std::vector<Entry> all;
  collect_live(all);
  inv_width_ = std::max(rate / events_per_bucket(size()), 1e-300);
  if (!(inv_width_ < 1e300)) inv_width_ = 1e300;
  // With nothing pending, later events start in the overflow and refill() jumps to them.
  current_ = now < kInf ? bucket_of(now) : -kMaxBucket;
  popped_in_cycle_ = events_in_cycle_ = 0;
  updates_since_retune_ = 0;
  for (const Entry& e : all) place(e);
  heap_.release_slack();
}

void EventQueue::heap_push(const Entry& e) {
  heap_.push_back(e);
  sift_up(heap_.size() - 1);
}

void EventQueue::pop_root() {
  --stored_;
  heap_[0] = heap_.back();
  heap_.pop_back();
  if (!heap_.empty()) sift_down(0);
}

void EventQueue::heapify() {
  for (std::size_t i = heap_.size() / 2; i-- > 0;) sift_down(i);
}

void EventQueue::sift_up(std::size_t pos) {
  const Entry e = heap_[pos];
  while (pos > 0) {
    const std::size_t parent = (pos - 1) >> 1;
    if (!(e.time < heap_[parent].time)) break;
    heap_[pos] = heap_[parent];
    pos = parent;
  }
  heap_[pos] = e;
}

void EventQueue::sift_down(std::size_t pos) {
  const Entry e = heap_[pos];
  for (;;) {
    std::size_t child = 2 * pos + 1;  // children past the end are +inf padding
    // The smaller child by a select: which one it is is a coin toss for the branch predictor.
    child += heap_[child + 1].time < heap_[child].time;
    if (!(heap_[child].time < e.time)) break;
    heap_[pos] = heap_[child];
    pos = child;
  }
  heap_[pos] = e;
}

void EventQueue::chain_of(std::uint32_t slot,
                          std::vector<std::pair<std::uint32_t, std::uint32_t>>& chunks) const {
  // The chain runs from the last chunk back to the first.
  chunks.clear();
  std::uint32_t p = tail_[slot];
  while (p != 0) {
    const std::uint32_t c = (p - 1) / kChunkSlots;
    chunks.emplace_back(c, (p - 1) % kChunkSlots);
    const std::uint32_t prev = static_cast<std::uint32_t>(pool_[c].slot[0].id);
    p = prev == 0 ? 0 : (prev + 1) * kChunkSlots;
  }
  std::reverse(chunks.begin(), chunks.end());
}

void EventQueue::renumber(const std::vector<int>& new_of) {
  BigVector<Record> rec(rec_.size());
  BigVector<std::uint8_t> hint(rec_.size());
  for (std::size_t id = 0; id < rec_.size(); ++id) rec[new_of[id]] = rec_[id];
  for (std::size_t id = 0; id < rec_.size(); ++id) hint[new_of[id]] = hint_[id];
  rec_.swap(rec);
  hint_.swap(hint);
  for (Entry& e : heap_) e.id = new_of[e.id];
  for (Entry& e : overflow_) e.id = new_of[e.id];
  std::vector<std::pair<std::uint32_t, std::uint32_t>> chunks;
  for (int s = 0; s < slots_; ++s) {
    chain_of(s, chunks);
    for (auto [c, last] : chunks)
      for (std::uint32_t k = 1; k <= last; ++k) pool_[c].slot[k].id = new_of[pool_[c].slot[k].id];
  }
}

// Buckets are saved as their entries in the order they were appended; appending them again
// on load rebuilds the same chunk boundaries, hence the same order into the heap.
void EventQueue::save(ArchiveWriter& out) const {
  std::vector<std::uint32_t> count(slots_, 0);
  std::vector<Entry> ring;
  ring.reserve(static_cast<std::size_t>(in_ring_));
  std::vector<std::pair<std::uint32_t, std::uint32_t>> chunks;
  for (int s = 0; s < slots_; ++s) {
    chain_of(s, chunks);
    for (auto [c, last] : chunks)
      for (std::uint32_t k = 1; k <= last; ++k) ring.push_back(pool_[c].slot[k]), ++count[s];
  }
  out.tag("EVQLAZY1");
  const std::vector<Entry> heap(heap_.begin(), heap_.end());
  out.put(rec_), out.put(heap), out.put(overflow_), out.put(count), out.put(ring);
  out.put(slots_), out.put(current_), out.put(in_ring_), out.put(inv_width_);
  out.put(popped_in_cycle_), out.put(events_in_cycle_), out.put(updates_since_retune_);
  out.put(stored_), out.put(finite_), out.put(until_rebuild_);
}

void EventQueue::load(ArchiveReader& in) {
  in.expect("EVQLAZY1");
  std::vector<std::uint32_t> count;
  std::vector<Entry> ring;
  std::vector<Entry> heap;
  in.get(rec_), in.get(heap), in.get(overflow_), in.get(count), in.get(ring);
  heap_.clear();
  for (const Entry& e : heap) heap_.push_back(e);
  in.get(slots_), in.get(current_), in.get(in_ring_), in.get(inv_width_);
  in.get(popped_in_cycle_), in.get(events_in_cycle_), in.get(updates_since_retune_);
  in.get(stored_), in.get(finite_), in.get(until_rebuild_);
  const auto bad = [&](const std::vector<Entry>& v) {
    return std::any_of(v.begin(), v.end(), [&](const Entry& e) {
      return e.id < 0 || static_cast<std::size_t>(e.id) >= rec_.size();
    });
  };
  std::uint64_t counted = 0;
  for (std::uint32_t c : count) counted += c;
  if (slots_ < 1 || !std::has_single_bit(static_cast<unsigned>(slots_)) ||
      count.size() != static_cast<std::size_t>(slots_) || counted != ring.size() ||
      static_cast<std::int64_t>(ring.size()) != in_ring_ ||
      stored_ != static_cast<std::int64_t>(heap_.size() + overflow_.size() + ring.size()) ||
      bad(heap) || bad(overflow_) || bad(ring) || current_ < -kMaxBucket || current_ > kMaxBucket ||
      !(inv_width_ > 0 && inv_width_ <= 1e300))
    throw std::runtime_error("checkpoint: inconsistent event queue");
  hint_.resize(rec_.size());
  for (std::size_t id = 0; id < rec_.size(); ++id)
    hint_[id] = static_cast<std::uint8_t>(rec_[id].stamp);
  pool_.assign(1, Chunk{});
  walk_ = 0;
  free_.clear();
  tail_.assign(slots_, 0);
  scratch_.clear();
  std::size_t next = 0;
  for (int s = 0; s < slots_; ++s)
    for (std::uint32_t k = 0; k < count[s]; ++k) append(s, ring[next++]);
  set_limits();
}

}  // namespace gpf
