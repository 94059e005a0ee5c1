#pragma once
// Batched pair predictions. All collision times of one disk with its candidate partners (the
// members of its neighbouring cells) come out of one loop without data-dependent branches:
// either from arrays, one per coordinate (earliest), or straight from the disks' records
// (earliest_in_records, which the engine uses). Tested one pair at a time, the "approaching?"
// and "do they meet?" branches would each go either way about half the time at random: ~10
// mispredicts per prediction, a third of the run time in dense systems.
#include <vector>

namespace gpf {

class PairBatch {
 public:
  // Lanes of a full 3 x 3 scan when the cells hold no more than usual: a little above the mean
  // count of a dense fluid (~9 with the disk itself), so that nearly every scan has this length.
  static constexpr int kFullScanLanes = 12;
  // The same for a scan that leaves the disk itself out (away from the grid's edges): 88 % of
  // them fit at nu = 0.7.
  static constexpr int kInteriorScanLanes = 8;

  // Room for `capacity` candidates.
  void reserve(int capacity);

  // Candidate s: index, state at its own clock, and the periodic image shift added to the
  // scanning disk's position for it (0 unless the cell was reached across a periodic edge).
  int* id() { return id_.data(); }
  double* x() { return x_.data(); }
  double* y() { return y_.data(); }
  double* vx() { return vx_.data(); }
  double* vy() { return vy_.data(); }
  double* t() { return t_.data(); }
  double* shift_x() { return sx_.data(); }
  double* shift_y() { return sy_.data(); }

  // Position in the candidate list of the disk that the disk at (ax, ay) with (avx, avy) at time
  // t meets first, strictly before `best` (then lowered to that time), or -1. The first n
  // candidates are tested (n a multiple of 4), with the shifts when `shifted`. The arithmetic is
  // that of pair_collision_time applied to the candidate moved to time t under gravity g, so the
  // times are those of a one-by-one scan in the same order, to the bit. The scanning disk may be
  // among the candidates (also as a periodic image): its relative velocity is exactly 0, so it is
  // never found approaching.
  int earliest(int n, bool shifted, double ax, double ay, double avx, double avy, double t,
               double g, double& best);

  // The same search over candidates read straight from the disks' records: candidate s is the
  // record at records + ids[s] * kRecordDoubles, which starts with x, y, vx, vy, t and is
  // 32-byte aligned; the shifts, when `shifted`, from shift_x() and shift_y(). With AVX2 the
  // records are loaded and transposed four at a time in registers (copying them into the arrays
  // above cost about as many instructions as the test itself); the times are those of
  // earliest() to the bit.
  static constexpr int kRecordDoubles = 8;
  // For tests: take the portable path of earliest_in_records even where AVX2 is available (both
  // must give the same bits). Not thread-safe; the default is the fastest path.
  static void use_portable_path(bool portable);
  int earliest_in_records(int n, bool shifted, const int* ids, const double* records, double ax,
                          double ay, double avx, double avy, double t, double g, double& best);

 private:
  [[gnu::noinline]] int earliest_in_records_portable(int n, bool shifted, const int* ids,
                                                     const double* records, double ax, double ay,
                                                     double avx, double avy, double t, double g,
                                                     double& best);
  std::vector<int> id_;
  std::vector<double> x_, y_, vx_, vy_, t_, sx_, sy_, zero_, time_;
};

}  // namespace gpf
