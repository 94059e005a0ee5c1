// The blocking analysis of stats/block_average.hpp against series whose error is known.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <sstream>

#include "stats/block_average.hpp"

namespace gpf {
namespace {

// x_t = phi x_{t-1} + e_t with unit Gaussian e_t: variance 1 / (1 - phi^2), and the mean of n
// samples has the variance var / n times the statistical inefficiency (1 + phi) / (1 - phi).
struct Ar1 {
  double phi;
  std::mt19937_64 rng;
  std::normal_distribution<double> noise{0.0, 1.0};
  double x = 0;
  Ar1(double p, std::uint64_t seed) : phi(p), rng(seed) {
    x = noise(rng) / std::sqrt(1 - phi * phi);  // start in the stationary distribution
  }
  double next() { return x = phi * x + noise(rng); }
  double true_error(std::uint64_t n) const {
    return std::sqrt((1 + phi) / (1 - phi) / (1 - phi * phi) / double(n));
  }
};

// The mean of one channel, the estimate whose error is analysed.
BlockError mean_error(BlockSeries& series) {
  return series.blocking([&](const double* s) { return s[0] / s[1]; });
}

BlockSeries fill(Ar1& process, std::uint64_t n, int min_blocks = 20) {
  BlockSeries series(2, min_blocks);
  for (std::uint64_t t = 0; t < n; ++t) {
    series.current()[0] += process.next();
    series.current()[1] += 1;  // count: the estimate is a ratio, as the channel's profiles are
    series.end_sample();
  }
  return series;
}

// The plateau test is one-sided at one standard deviation of the longer blocks, so that a rise
// that is consistent over the levels is not taken for noise; its price is that about 8-10 % of
// runs with a true plateau are marked as lower bounds (measured over 200 seeds at phi = 0 and
// 0.9). 20 seeds: at most 6 marked (the mean is 2; 6 or more has a probability below 1 %).
TEST(Blocking, FindsThePlateauOfACorrelatedSeriesAtItsKnownError) {
  // phi = 0.9: inefficiency 19, correlation time ~10 samples; 2^17 samples give stored blocks of
  // 256-512 samples, far beyond the correlations.
  int marked = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    Ar1 process(0.9, seed);
    const std::uint64_t n = 1u << 17;
    BlockSeries series = fill(process, n);
    const BlockError e = mean_error(series);
    marked += e.lower_bound;
    // Read from >= 40 blocks: a relative scatter of <= 1 / sqrt(2 * 39) = 11 %; 35 % is three
    // of those.
    EXPECT_NEAR(e.error / process.true_error(n), 1.0, 0.35) << "seed " << seed;
  }
  EXPECT_LE(marked, 6);
}

TEST(Blocking, NaiveErrorsOfTheSameSeriesWouldBeFarTooSmall) {
  // What the plateau protects against: the error from blocks of single samples is smaller by
  // sqrt(inefficiency) = sqrt(19) = 4.4. Blocks of one sample: fewer samples than stored blocks.
  Ar1 process(0.9, 7);
  const std::uint64_t n = 300;  // < 320 stored blocks: one sample per block, longest 8
  BlockSeries series = fill(process, n);
  EXPECT_EQ(series.samples_per_block(), 1u);
  const BlockError e = mean_error(series);
  EXPECT_TRUE(e.lower_bound) << "blocks of at most 8 samples cannot reach the plateau";
  EXPECT_LT(e.error, 0.5 * process.true_error(n));
}

TEST(Blocking, ReportsALowerBoundWhenTheRunIsShorterThanItsCorrelations) {
  // phi = 0.999: correlation time ~1000 samples; 8000 samples give stored blocks of ~16 and the
  // longest blocks of ~256 samples, so the error is still growing there.
  for (std::uint64_t seed : {1, 2, 3}) {
    Ar1 process(0.999, seed);
    const std::uint64_t n = 8000;
    BlockSeries series = fill(process, n);
    const BlockError e = mean_error(series);
    EXPECT_TRUE(e.lower_bound) << "seed " << seed;
    EXPECT_LT(e.error, process.true_error(n)) << "seed " << seed;
  }
}

TEST(Blocking, UncorrelatedSamplesHaveTheirPlateauAtTheFinestBlocks) {
  int marked = 0, at_finest = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    Ar1 process(0.0, seed);
    const std::uint64_t n = 100000;
    BlockSeries series = fill(process, n);
    const BlockError e = mean_error(series);
    marked += e.lower_bound;
    at_finest += !e.lower_bound && e.block_samples == series.samples_per_block();
    EXPECT_NEAR(e.error / process.true_error(n), 1.0, 0.35) << "seed " << seed;
  }
  EXPECT_LE(marked, 6);  // as above
  EXPECT_GE(at_finest, 10);
}

// The inefficiency p0 (e / e0)^2 is exact when the stored blocks (p0 samples) are shorter than
// the correlations; when they are longer, the stored blocks are independent and it can only say
// "at most about p0".
TEST(Blocking, InefficiencyIsTheKnownOneWhenTheStoredBlocksAreShorterThanTheCorrelations) {
  // phi = 0.95: s = 39, correlation time ~20 samples; 1500 samples give stored blocks of 4
  // samples, merged up to 64 (3 correlation times). The plateau is read where the blocks are 1-3
  // correlation times long, where the error is still ~15 % short of its limit (as in the error
  // tests above), ~25 % squared: the mean over 20 seeds measured 0.75 s. The bound 0.6 s would
  // fail for an estimate that ignored the correlations beyond the stored blocks (4 / 39 = 0.1 s),
  // and 1.2 s for one that counted them twice.
  double sum = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    Ar1 process(0.95, seed);
    BlockSeries series = fill(process, 1500);
    ASSERT_LE(series.samples_per_block(), 4u);
    sum += mean_error(series).inefficiency;
  }
  const double s = (1 + 0.95) / (1 - 0.95);
  std::printf("mean inefficiency / s = %.3f\n", sum / 20 / s);
  EXPECT_GT(sum / 20 / s, 0.6);
  EXPECT_LT(sum / 20 / s, 1.2);
  // Independent samples in blocks of one: s = 1 within the plateau's scatter.
  double sum1 = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    Ar1 process(0.0, seed);
    BlockSeries series = fill(process, 300);
    ASSERT_EQ(series.samples_per_block(), 1u);
    sum1 += mean_error(series).inefficiency;
  }
  std::printf("mean inefficiency of independent samples = %.3f\n", sum1 / 20);
  EXPECT_NEAR(sum1 / 20, 1.0, 0.3);
}

TEST(Blocking, CheckpointRoundTripGivesTheSameErrors) {
  Ar1 a(0.8, 5);
  BlockSeries series = fill(a, 5000);
  const BlockError before = mean_error(series);
  std::stringstream buffer;
  series.save(buffer);
  BlockSeries loaded;
  loaded.load(buffer);
  const BlockError after = mean_error(loaded);
  EXPECT_EQ(before.error, after.error);
  EXPECT_EQ(before.lower_bound, after.lower_bound);
  EXPECT_EQ(before.block_samples, after.block_samples);
}

}  // namespace
}  // namespace gpf
