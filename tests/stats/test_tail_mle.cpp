// The maximum-likelihood tail reading of stats/tail_mle.hpp on samples of known distributions.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "stats/tail_mle.hpp"

namespace gpf {
namespace {

constexpr double kUMin = 2.5;

// Histogram of a body uniform on [0, kUMin) (body_count samples) and a tail above kUMin drawn by
// `tail` (tail_count samples), in bins of 0.25 over [0, 15) plus the overflow.
struct Histogram {
  std::vector<double> edges, counts;
  double overflow = 0;
};

template <class Tail>
Histogram histogram(std::uint64_t seed, int body_count, int tail_count, Tail&& tail) {
  Histogram h;
  for (int i = 0; i <= 60; ++i) h.edges.push_back(0.25 * i);
  h.counts.assign(60, 0.0);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const auto add = [&](double u) {
    if (u >= 15) {
      h.overflow += 1;
      return;
    }
    h.counts[std::size_t(u / 0.25)] += 1;
  };
  for (int i = 0; i < body_count; ++i) add(kUMin * uniform(rng));
  for (int i = 0; i < tail_count; ++i) add(tail(uniform(rng)));
  return h;
}

// u_min candidates keep at least a tenth of the tail's 20000 counts: with only the last few
// dozen counts left, any smooth tail looks like a power law and no test can tell the models
// apart, which is where the Kolmogorov-Smirnov choice of u_min goes for tails that are not
// power laws.
TailMleFit fit(const Histogram& h, double min_tail_count = 2000) {
  TailMleOptions o;
  o.min_tail_count = min_tail_count;
  return fit_tail_mle(h.edges, h.counts, h.overflow, o);
}

TEST(TailMle, BinProbabilitiesOfEachModelSumToOne) {
  for (TailModel m :
       {TailModel::power_law, TailModel::exponential, TailModel::stretched_exponential}) {
    double sum = 0;
    for (int i = 0; i < 50; ++i)
      sum += tail_bin_probability(m, 3.0, 2.0, 2.0 + 0.3 * i, 2.0 + 0.3 * (i + 1));
    sum += tail_bin_probability(m, 3.0, 2.0, 17.0, INFINITY);
    EXPECT_NEAR(sum, 1.0, 1e-12);
  }
}

TEST(TailMle, RecoversTheExponentOfAParetoTailAndPrefersItToTheAlternatives) {
  // alpha = 6 (the paper's range): u = u_min U^(-1 / (alpha - 1)).
  const double alpha = 6;
  const Histogram h = histogram(
      3, 50000, 20000, [&](double U) { return kUMin * std::pow(1 - U, -1 / (alpha - 1)); });
  const TailMleFit f = fit(h);
  ASSERT_TRUE(f.ok);
  // The bootstrap error of 20000 tail counts is about (alpha - 1) / sqrt(n) = 0.035 plus the
  // spread of u_min; the exponent must lie within four of them.
  EXPECT_GT(f.alpha_err, 0.005);
  EXPECT_LT(f.alpha_err, 0.3);
  EXPECT_NEAR(f.alpha, alpha, 4 * f.alpha_err);
  // u_min cannot be below where the tail begins (the uniform body does not fit a power law); it
  // may be a little above.
  EXPECT_GE(f.u_min, kUMin);
  EXPECT_LE(f.u_min, 4.0);
  EXPECT_GT(f.lr_exponential, 0);
  EXPECT_LT(f.p_exponential, 0.01);
  EXPECT_GT(f.lr_stretched, 0);
  EXPECT_LT(f.p_stretched, 0.01);
}

TEST(TailMle, RejectsAPowerLawForAStretchedExponentialTail) {
  // P(u > x) = exp(-b (x^1.5 - u_min^1.5)), b = 0.5: the granular gases' high-velocity tail.
  const double b = 0.5;
  const Histogram h = histogram(5, 50000, 20000, [&](double U) {
    return std::pow(std::pow(kUMin, 1.5) - std::log(1 - U) / b, 2.0 / 3.0);
  });
  const TailMleFit f = fit(h);
  ASSERT_TRUE(f.ok);
  EXPECT_LT(f.lr_stretched, 0);
  EXPECT_LT(f.p_stretched, 0.01);
  EXPECT_NEAR(f.b, b, 0.1 * b) << "fitted over [u_min, inf), which the tail fills from 2.5";
}

TEST(TailMle, RejectsAPowerLawForAnExponentialTail) {
  const double lambda = 2;
  const Histogram h =
      histogram(7, 50000, 20000, [&](double U) { return kUMin - std::log(1 - U) / lambda; });
  const TailMleFit f = fit(h);
  ASSERT_TRUE(f.ok);
  EXPECT_LT(f.lr_exponential, 0);
  EXPECT_LT(f.p_exponential, 0.01);
  EXPECT_NEAR(f.lambda, lambda, 0.1 * lambda);
}

TEST(TailMle, RefusesATailWithTooFewCounts) {
  const Histogram h = histogram(9, 20, 20, [&](double U) { return kUMin / (1 - U); });
  EXPECT_FALSE(fit(h, 50).ok);
  EXPECT_TRUE(std::isnan(fit(h, 50).alpha));
}

TEST(TailMle, SameCountsSameFitBitForBit) {
  const Histogram h = histogram(11, 5000, 2000, [&](double U) { return kUMin / (1 - U); });
  TailMleOptions o;
  o.min_tail_count = 500;
  o.bootstrap = 40;
  const TailMleFit a = fit_tail_mle(h.edges, h.counts, h.overflow, o);
  const TailMleFit b = fit_tail_mle(h.edges, h.counts, h.overflow, o);
  EXPECT_EQ(a.alpha, b.alpha);
  EXPECT_EQ(a.alpha_err, b.alpha_err);
}

}  // namespace
}  // namespace gpf
