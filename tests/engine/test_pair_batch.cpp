// The batched, vectorised pair kernel against a one-by-one scan with pair_collision_time: the
// same earliest partner and the same time to the bit, ties to the first in order, the scanning
// disk itself (also as a periodic image) never chosen.
#include <gtest/gtest.h>

#include <random>

#include "engine/pair_batch.hpp"
#include "engine/prediction.hpp"

using namespace gpf;

namespace {

struct Candidate {
  double x, y, vx, vy, t, sx, sy;
};

// Reference: candidate moved to time t under gravity g, then pair_collision_time.
int one_by_one(const std::vector<Candidate>& c, double ax, double ay, double avx, double avy,
               double t, double g, double& best) {
  int first = -1;
  for (size_t s = 0; s < c.size(); ++s) {
    const double dt = t - c[s].t, gdt = g * dt;
    const double dx = (ax + c[s].sx) - (c[s].x + (c[s].vx + 0.5 * gdt) * dt);
    const double dy = (ay + c[s].sy) - (c[s].y + c[s].vy * dt);
    const double when = t + pair_collision_time(dx, dy, avx - (c[s].vx + gdt), avy - c[s].vy);
    if (when < best) best = when, first = static_cast<int>(s);
  }
  return first;
}

int batched(PairBatch& b, const std::vector<Candidate>& c, bool shifted, double ax, double ay,
            double avx, double avy, double t, double g, double& best) {
  for (size_t s = 0; s < c.size(); ++s) {
    b.x()[s] = c[s].x, b.y()[s] = c[s].y, b.vx()[s] = c[s].vx, b.vy()[s] = c[s].vy;
    b.t()[s] = c[s].t, b.shift_x()[s] = c[s].sx, b.shift_y()[s] = c[s].sy;
  }
  return b.earliest(static_cast<int>(c.size()), shifted, ax, ay, avx, avy, t, g, best);
}

}  // namespace

TEST(PairBatch, AgreesBitForBitWithOneByOneScan) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> pos(-2.5, 2.5), vel(-3, 3), age(0, 0.5);
  PairBatch batch;
  batch.reserve(64);
  int found = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    const int n = 4 * (1 + trial % 5);  // lane counts are multiples of 4, 12 the usual one
    const bool shifted = trial % 3 == 0;
    const double g = trial % 2 ? 1.0 : 0.0, t = 1.0;
    std::vector<Candidate> c(n);
    for (auto& k : c) {
      k = {pos(rng), pos(rng), vel(rng), vel(rng), t - age(rng), 0, 0};
      if (shifted) k.sx = (rng() % 3 - 1.0) * 40, k.x += k.sx;
    }
    // Some exact ties and overlapping approaching pairs.
    if (trial % 7 == 0) c[n - 1] = c[n / 2];
    if (trial % 11 == 0) c[0] = {0.5, 0.0, 1.0, 0.0, t, 0, 0};
    double best_ref = trial % 4 ? kNever : 0.3 + t, best = best_ref;
    const int ref = one_by_one(c, 0, 0, 0.5, -0.25, t, g, best_ref);
    const int got = batched(batch, c, shifted, 0, 0, 0.5, -0.25, t, g, best);
    ASSERT_EQ(got, ref) << "trial " << trial;
    ASSERT_EQ(best, best_ref) << "trial " << trial;  // exact equality: same arithmetic
    found += got >= 0;
  }
  EXPECT_GT(found, 5000);  // the test exercises hits, not only misses
}

TEST(PairBatch, NeverPicksTheScanningDiskOrItsImage) {
  PairBatch batch;
  batch.reserve(16);
  // The disk itself, unshifted and as images 40 away, at its own clock: relative velocity 0.
  std::vector<Candidate> c = {{3, 4, 1, -2, 2, 0, 0},
                              {3 - 40, 4, 1, -2, 2, 40, 0},
                              {3, 4 + 40, 1, -2, 2, 0, -40},
                              {3, 4, 1, -2, 2, 0, 0}};
  double best = kNever;
  EXPECT_EQ(batched(batch, c, true, 3, 4, 1, -2, 2, 1.0, best), -1);
  EXPECT_EQ(best, kNever);
}

// Candidates read straight from 64-byte records (x, y, vx, vy, t first), in a scrambled order
// and with repeats, as a neighbour scan hands them over, with and without image shifts: the same
// partner and time, to the bit, as the one-by-one scan.
TEST(PairBatch, RecordsAgreeBitForBitWithOneByOneScan) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> pos(-2.5, 2.5), vel(-3, 3), age(0, 0.5);
  constexpr int kRecords = 64, R = PairBatch::kRecordDoubles;
  struct alignas(64) Record {
    double v[R];
  };
  std::vector<Record> records(kRecords);
  PairBatch batch;
  batch.reserve(64);
  int found = 0, ties = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    const double g = trial % 2 ? 1.0 : 0.0, t = 1.0;
    for (auto& r : records) {
      r = {{pos(rng), pos(rng), vel(rng), vel(rng), t - age(rng), 0, 0, 0}};
      // Values after t that the kernel must not read as part of the state.
      for (int k = 5; k < R; ++k) r.v[k] = std::nan("");
    }
    if (trial % 11 == 0)
      records[3].v[0] = 0.5, records[3].v[1] = 0, records[3].v[2] = 1, records[3].v[3] = 0,
      records[3].v[4] = t;  // overlapping, approaching
    const int n = 4 * (1 + trial % 5);
    std::vector<int> ids(n);
    for (auto& id : ids) id = static_cast<int>(rng() % kRecords);
    if (trial % 7 == 0) ids[n - 1] = ids[n / 2];  // the same disk twice: an exact tie
    const bool shifted = trial % 3 == 0;  // periodic images: the scanning disk is moved instead
    std::vector<Candidate> c(n);
    for (int s = 0; s < n; ++s) {
      const double* r = records[ids[s]].v;
      c[s] = {r[0], r[1], r[2], r[3], r[4], 0, 0};
      if (shifted) c[s].sx = (rng() % 3 - 1.0) * 40, c[s].sy = (rng() % 3 - 1.0) * 30;
      batch.shift_x()[s] = c[s].sx, batch.shift_y()[s] = c[s].sy;
    }
    double best_ref = trial % 4 ? kNever : 0.3 + t, best = best_ref;
    const int ref = one_by_one(c, 0.1, -0.2, 0.5, -0.25, t, g, best_ref);
    PairBatch::use_portable_path(trial / 2 % 2 == 0);  // both paths, each with and without g
    const int got = batch.earliest_in_records(n, shifted, ids.data(), records[0].v, 0.1, -0.2, 0.5,
                                              -0.25, t, g, best);
    ASSERT_EQ(got, ref) << "trial " << trial;
    ASSERT_EQ(best, best_ref) << "trial " << trial;
    found += got >= 0;
    ties += trial % 7 == 0 && got == n / 2;
  }
  PairBatch::use_portable_path(false);
  EXPECT_GT(found, 5000);  // hits, not only misses
  EXPECT_GT(ties, 10);     // the tie rule was exercised: the first of two equal times won
}
