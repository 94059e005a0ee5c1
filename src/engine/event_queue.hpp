#pragma once
// One pending event per particle, kept in an indexed binary min-heap on event time: the next
// event is the top, and a particle's key moves up or down in O(log N) when re-predicted.
#include <cstdint>
#include <vector>

namespace gpf {

class EventQueue {
 public:
  explicit EventQueue(int n = 0) { reset(n); }

  void reset(int n) {
    heap_.resize(n);
    pos_.resize(n);
    for (int i = 0; i < n; ++i) {
      heap_[i] = {kInf, i};
      pos_[i] = i;
    }
  }
  int size() const { return static_cast<int>(heap_.size()); }
  int top() const { return heap_[0].id; }
  double top_time() const { return heap_[0].time; }
  double time_of(int id) const { return heap_[pos_[id]].time; }

  void update(int id, double time) {
    int k = pos_[id];
    const double old = heap_[k].time;
    heap_[k].time = time;
    if (time < old)
      sift_up(k);
    else
      sift_down(k);
  }

 private:
  static constexpr double kInf = __builtin_inf();
  struct Entry {
    double time;
    int id;
  };

  void place(int k, Entry e) {
    heap_[k] = e;
    pos_[e.id] = k;
  }
  void sift_up(int k) {
    const Entry e = heap_[k];
    while (k > 0) {
      const int parent = (k - 1) >> 1;
      if (!(e.time < heap_[parent].time)) break;
      place(k, heap_[parent]);
      k = parent;
    }
    place(k, e);
  }
  void sift_down(int k) {
    const Entry e = heap_[k];
    const int n = size();
    for (;;) {
      int child = 2 * k + 1;
      if (child >= n) break;
      if (child + 1 < n && heap_[child + 1].time < heap_[child].time) ++child;
      if (!(heap_[child].time < e.time)) break;
      place(k, heap_[child]);
      k = child;
    }
    place(k, e);
  }

  std::vector<Entry> heap_;
  std::vector<int> pos_;
};

}  // namespace gpf
