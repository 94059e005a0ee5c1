#pragma once
// One pending event per particle in a lazy-deletion calendar queue (after Paul, J. Comput. Phys.
// 221, 615, 2007): events of the current time bucket sit in a small binary heap, later ones in
// unsorted per-bucket chunk lists, the far future in an overflow list. An update never unlinks:
// it bumps the id's stamp and appends a new {time, id, stamp} entry; entries whose stamp is no
// longer the id's are dead and dropped when they surface. An append writes one cache line (the
// bucket's tail chunk) instead of the three or four list neighbours a linked queue touches,
// and the heap holds the times themselves, so sifts never leave it. That is what keeps a
// million-disk run from stalling on cache misses.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "engine/big_vector.hpp"

namespace gpf {

class EventQueue {
 public:
  explicit EventQueue(int n = 0) { reset(n); }

  // All n ids pending at time +inf.
  void reset(int n);
  int size() const { return static_cast<int>(rec_.size()); }

  // The id with the earliest time (ties: any, but always the same for the same history).
  int top() {
    settle();
    return heap_.empty() ? 0 : heap_[0].id;
  }
  double top_time() {
    settle();
    return heap_.empty() ? kInf : heap_[0].time;
  }
  double time_of(int id) const { return rec_[id].time; }
  // The ids most likely to come next after top(): the children of the heap root (-1 if none;
  // only a prefetch hint, it may name an id whose entry there is already dead).
  int runner_up(int k) const {
    return static_cast<std::size_t>(k + 1) < heap_.size() ? heap_[k + 1].id : -1;
  }
  // Buckets moved into the heap so far. When it changes, the heap holds a new bucket: the next
  // 32 or 128 events, whose ids for_each_in_heap() visits (dead ones too; a hint for
  // prefetching, not part of the saved state).
  std::uint64_t refills() const { return refills_; }
  template <class F>
  void for_each_in_heap(F f) const {
    for (const Entry& e : heap_) f(e.id);
  }
  // Starts loading what update(id, ...) and the stamp check of id's entry will read.
  void prefetch(int id) const { __builtin_prefetch(&rec_[id]); }
  std::size_t memory_bytes() const;

  // Gives id a new time (+inf: no event); its old entry, wherever it is, is dead from then on.
  void update(int id, double time);
  // The same for the id at the top, whose event the caller has just handled: its entry leaves
  // the heap at once (or takes the new time in place) instead of surfacing dead later. Only for
  // top(): a caller knows which id that is, where testing for it here would be a coin toss for
  // the branch predictor (the top and a collision partner alternate).
  void update_top(int id, double time);
  // Re-measures the bucket width from the pending times (after a bulk of updates).
  void retune_now() {
    if (size() > 0) retune(earliest_pending());
  }

  // Id p becomes new_of[p], with every list and the heap kept as they are.
  void renumber(const std::vector<int>& new_of);

  void save(class ArchiveWriter& out) const;
  void load(class ArchiveReader& in);

 private:
  static constexpr double kInf = __builtin_inf();
  // Bucket numbers are clamped to +-kMaxBucket so that differences of two never overflow.
  static constexpr std::int64_t kMaxBucket = std::int64_t(1) << 61;

  struct Entry {
    double time;
    std::int32_t id;
    std::uint32_t stamp;
  };
  // What the queue keeps per id, in one 16-byte record: the stamp of its live entry and the
  // time for time_of and retune.
  struct Record {
    double time;
    std::uint32_t stamp;
    std::uint32_t unused;
  };
  // A bucket is a chain of 128-byte chunks (two cache lines): slot 0 links to the previous
  // chunk (its id field; 0 = none, chunk 0 is never used), slots 1-7 hold entries. With 64-byte
  // chunks of 3 entries, chaining a new chunk on every third append to a bucket cost a
  // mispredict about once per collision; appends still write one line.
  static constexpr std::uint32_t kChunkSlots = 8;
  struct alignas(64) Chunk {
    Entry slot[kChunkSlots];
  };

  bool live(const Entry& e) const { return rec_[e.id].stamp == e.stamp; }
  // False only for dead entries, from a 1-byte array that stays in cache where the records
  // do not: it drops most dead entries without a cache miss each.
  bool maybe_live(const Entry& e) const {
    return hint_[e.id] == static_cast<std::uint8_t>(e.stamp);
  }
  void settle() {
    if (heap_.empty() || !live(heap_[0])) settle_slow();
  }
  void settle_slow();  // drops dead roots and refills until the root is live or all is empty
  double earliest_pending() const;

  std::int64_t bucket_of(double t) const {
    const double scaled = t * inv_width_;
    // Event times are not negative: truncation is the floor there, without its dozen
    // instructions (no SSE4.1 round in the baseline build).
    if (scaled >= 0 && scaled < double(kMaxBucket)) return static_cast<std::int64_t>(scaled);
    const double k = std::floor(scaled);
    return k < double(kMaxBucket) ? (k > -double(kMaxBucket) ? std::int64_t(k) : -kMaxBucket)
                                  : kMaxBucket;
  }
  std::uint32_t slot_of(std::int64_t k) const {  // slots_ is a power of two
    return static_cast<std::uint32_t>(k & (slots_ - 1));
  }
  // Into the heap, a bucket or the overflow, by its time (whose bucket is k).
  void place(const Entry& e) { place(e, bucket_of(e.time)); }
  // Inline for the usual case, a bucket of the ring: called out of line, the prologue and
  // epilogue of a function that may also push to the heap or the overflow are half its cost.
  [[gnu::always_inline]] void place(const Entry& e, std::int64_t k) {
    // current_ < k < current_ + slots_, in one comparison.
    if (static_cast<std::uint64_t>(k - current_ - 1) < static_cast<std::uint64_t>(slots_ - 1)) {
      append(slot_of(k), e);
      ++in_ring_;
    } else {
      place_outside_ring(e, k);
    }
  }
  [[gnu::noinline]] void place_outside_ring(const Entry& e, std::int64_t k);  // heap, overflow
  [[gnu::always_inline]] void append(std::uint32_t slot, const Entry& e) {
    std::uint32_t p = tail_[slot];
    if (p % kChunkSlots == 0) p = chain_chunk(p);
    pool_[p / kChunkSlots].slot[p % kChunkSlots] = e;
    tail_[slot] = p + 1;
  }
  // An empty bucket, or one whose last chunk is full, after the entry at tail: chains a new
  // chunk and returns the position of its first entry. Apart, so that append stays small.
  [[gnu::noinline]] std::uint32_t chain_chunk(std::uint32_t tail);
  void set_limits();  // heap_limit_ and dead_limit_ from size()
  // Stamps id's record with the new time; returns its new entry.
  Entry restamp(int id, double time);
  void check_limits();  // retune or rebuild when the heap or the dead entries grew too large
  void take_bucket(std::uint32_t slot, std::vector<Entry>& out);  // empties it, in chain order
  void refill();  // advance to the next non-empty bucket
  void redistribute_overflow();
  void retune(double now);                     // new bucket width from the observed event rate
  void rebuild();                              // drops every dead entry and re-places the live ones
  void collect_live(std::vector<Entry>& out);  // takes every live entry out, empties the rest
  // The chunks of a bucket in the order they were filled, with their entry counts.
  void chain_of(std::uint32_t slot,
                std::vector<std::pair<std::uint32_t, std::uint32_t>>& chunks) const;
  void heap_push(const Entry& e);
  void pop_root();
  // One step of walking the next bucket's chain ahead of time: chunks are linked, so reading
  // a bucket cold would wait for one miss after another.
  void walk_step() {
    if (walk_ == 0 || walk_ >= pool_.size()) return;
    walk_ = static_cast<std::uint32_t>(pool_[walk_].slot[0].id);
    __builtin_prefetch(&pool_[walk_]);
  }
  void sift_up(std::size_t pos);
  void sift_down(std::size_t pos);
  void heapify();

  BigVector<Record> rec_;
  BigVector<std::uint8_t> hint_;  // the low byte of each id's stamp
  // The heap's array, followed by entries at +inf up to twice its size and more: every node
  // then has two children to compare, and sift_down ends only where its entry fits, not also
  // where the array ends (two exits to guess would cost a mispredict more per event).
  class PaddedHeap {
   public:
    std::size_t size() const { return n_; }
    bool empty() const { return n_ == 0; }
    Entry& operator[](std::size_t k) { return slots_[k]; }
    const Entry& operator[](std::size_t k) const { return slots_[k]; }
    const Entry* begin() const { return slots_.data(); }
    const Entry* end() const { return slots_.data() + n_; }
    Entry* begin() { return slots_.data(); }
    Entry* end() { return slots_.data() + n_; }
    const Entry& back() const { return slots_[n_ - 1]; }
    void push_back(const Entry& e) {
      make_room(n_ + 1);
      slots_[n_++] = e;
    }
    void pop_back() { slots_[--n_] = kPad; }
    // Appends the entries of [first, last) for which keep(entry) holds, without a branch on it
    // (in a bucket, live and dead entries come at random).
    template <class Keep>
    std::size_t append_if(const Entry* first, const Entry* last, Keep keep) {
      const std::size_t before = n_;
      make_room(n_ + static_cast<std::size_t>(last - first));
      for (; first != last; ++first) {
        slots_[n_] = *first;
        n_ += keep(*first);
      }
      slots_[n_] = kPad;  // the last one written may have been dropped
      return n_ - before;
    }
    void clear() {
      std::fill(slots_.begin(), slots_.begin() + static_cast<std::ptrdiff_t>(n_), kPad);
      n_ = 0;
    }
    std::size_t capacity() const { return slots_.capacity(); }
    // A heap that once held a whole queue (all times in one bucket, before the first retune)
    // need not keep that memory.
    void release_slack() {
      if (slots_.size() > 8 * n_ + 1024) {
        slots_.resize(4 * n_ + 8);
        slots_.shrink_to_fit();
      }
    }

   private:
    // Padding for a heap of up to `count` entries: the children of its last node, and one more.
    void make_room(std::size_t count) {
      if (slots_.size() < 2 * count + 3) slots_.resize(4 * count + 4, kPad);
    }
    static constexpr Entry kPad{kInf, 0, 0};
    std::vector<Entry> slots_;
    std::size_t n_ = 0;
  };
  PaddedHeap heap_;
  std::vector<Entry> overflow_;
  BigVector<Chunk> pool_;
  std::vector<std::uint32_t> free_;  // chunks not in any bucket
  // Per ring slot: the pool position (chunk * kChunkSlots + slot) after its last entry, 0 if
  // the bucket is empty. A position that is a multiple of kChunkSlots means a full chunk.
  std::vector<std::uint32_t> tail_;
  std::vector<Entry> scratch_;  // a bucket on its way into the heap
  std::uint32_t walk_ = 0;      // the chunk walk_step() reads next (0: none); only a hint
  int slots_ = 1;               // a power of two
  std::int64_t current_ = 0;    // absolute bucket whose events are in the heap
  std::int64_t in_ring_ = 0;    // entries in the ring, live or dead
  double inv_width_ = 1;
  std::int64_t popped_in_cycle_ = 0;  // buckets advanced since the last retune
  std::int64_t events_in_cycle_ = 0;
  int updates_since_retune_ = 0;
  std::int64_t stored_ = 0;  // entries in heap, ring and overflow, live or dead
  std::int64_t finite_ = 0;  // ids with a finite time, i.e. live entries
  // Updates left before a rebuild that guarantees no dead entry's 32-bit stamp can come round
  // to its id's stamp again.
  std::int64_t until_rebuild_ = 0;
  std::uint64_t refills_ = 0;
  // A heap this large means buckets far too wide (eight buckets' worth): retune. More dead
  // entries than dead_limit_: rebuild. Both follow from size().
  std::size_t heap_limit_ = 0;
  std::int64_t dead_limit_ = 0;
};

}  // namespace gpf
