// ChannelStatistics on synthetic snapshots and collision records whose answers are known.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <sstream>
#include <vector>

#include "stats/channel_statistics.hpp"
#include "stats/tail_fit.hpp"
#include "stats/tail_mle.hpp"
#include "stats/time_series.hpp"
#include "stats_test_support.hpp"

namespace gpf {
namespace {

using namespace stats_test;

bool verbose() {
  return std::getenv("GPF_TEST_VERBOSE") != nullptr;
}

// Feeds `samples` snapshots, one time unit apart, after begin(0).
template <class Fill>
void feed(ChannelStatistics& st, const EngineConfig& e, int samples, std::mt19937_64& rng,
          Fill&& fill, int first = 1) {
  if (!st.started()) st.begin(0);
  for (int k = first; k < first + samples; ++k) {
    Snapshot s = uniform_snapshot(e, k, rng);
    fill(s);
    st.sample(s);
  }
}

// ---------------------------------------------------------------------------------------------
// Maxwellian velocities in every bin.

TEST(ChannelStatistics, MaxwellianIsGaussianInEveryBin) {
  const EngineConfig e = box(900, 40, 31);
  StatsConfig sc;
  sc.pair_range = 3;  // correlations are not under test here; keeps the test fast
  ChannelStatistics st(sc, e);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> gauss(0, 1);
  constexpr int kSamples = 3000;
  feed(st, e, kSamples, rng, [&](Snapshot& s) {
    for (int i = 0; i < e.particles; ++i) s.vx[i] = 4 + gauss(rng), s.vy[i] = gauss(rng);
  });
  const Results r(st.results());
  for (int b = 0; b < sc.bins; ++b) {
    // Disk visits of the bin: nu L dy / (pi / 4) per sample.
    const double n = r("profiles/nu", b) * e.length * (e.width / sc.bins) / (kPi / 4) * kSamples;
    // Standard errors of skewness and kurtosis of n independent Gaussian draws; 4 sigma, so
    // that 36 checks at a fixed seed pass by design, not luck (p ~ 36 x 6e-5).
    const double se_skew = std::sqrt(6 / n), se_kurt = std::sqrt(24 / n);
    EXPECT_NEAR(r("profiles/skew_ux", b), 0, 4 * se_skew) << "bin " << b;
    EXPECT_NEAR(r("profiles/skew_uy", b), 0, 4 * se_skew) << "bin " << b;
    EXPECT_NEAR(r("profiles/kurt_ux", b), 3, 4 * se_kurt) << "bin " << b;
    EXPECT_NEAR(r("profiles/kurt_uy", b), 3, 4 * se_kurt) << "bin " << b;
    // The block error must estimate the same standard error: with 20-39 blocks it is itself
    // uncertain by ~15 %, so a factor 1.6 either way is a > 3 sigma band.
    EXPECT_GT(r("profiles/kurt_ux_err", b), se_kurt / 1.6) << "bin " << b;
    EXPECT_LT(r("profiles/kurt_ux_err", b), se_kurt * 1.6) << "bin " << b;
    // A Gaussian tail is curved in log-log (local slope -x^2), so over the fit range (2.5 to
    // ~3.7 sigma at this sample size) the fitted exponent is ~8-9, not far from real power laws
    // (the paper's 5.5-7). What tells them apart is the exponent the same fit gives for an exact
    // Gaussian over the same bins: a Gaussian sample must agree with it within its error
    // (3.5 sigma: 72 checks at a fixed seed), a power law is far below (PowerLawTailIsRecovered).
    for (const char* side : {"x_pos", "x_neg", "y_pos", "y_neg"}) {
      const std::string sd = side;
      const double alpha = r("tails/alpha_" + sd, b), err = r("tails/alpha_" + sd + "_err", b);
      const double gauss_alpha = r("tails/alpha_gaussian_" + sd, b);
      if (verbose())
        std::printf("bin %d %s alpha %.2f +- %.2f gaussian %.2f chi2 %.2f\n", b, side, alpha, err,
                    gauss_alpha, r("tails/chi2_" + sd, b));
      if (std::isnan(alpha)) continue;  // refused: fine for a Gaussian
      EXPECT_NEAR(alpha, gauss_alpha, 3.5 * err) << "bin " << b << " " << side;
      EXPECT_GT(gauss_alpha, 7.5);  // and it is not a small exponent
    }
    // L1 distance from N(0,1): its expectation for this many independent Gaussian draws is
    // l1_noise; the sum of ~60 |deviations| fluctuates by ~10 % about it, so 1.5x is a wide band
    // that a visibly non-Gaussian histogram (l1 >> noise, see the power-law test) exceeds.
    EXPECT_LT(r("gaussianity/l1_x", b), 1.5 * r("gaussianity/l1_noise_x", b)) << "bin " << b;
    EXPECT_LT(r("gaussianity/l1_y", b), 1.5 * r("gaussianity/l1_noise_y", b)) << "bin " << b;
    EXPECT_NEAR(r("gaussianity/excess_kurtosis_x", b), 0, 4 * se_kurt);
    // P(0) of a unit Gaussian density, 1 / sqrt(2 pi) = 0.399, averaged over the centre bin of
    // width 0.2 (-0.2 %); counting error of the centre bin ~ 1 / sqrt(n * 0.08) < 1 %: 3 %.
    EXPECT_NEAR(r("vdf/ux_P0", b), 0.3989, 0.03 * 0.3989);
  }
  // Bin_instantaneous removes each bin's own mean at every sample, so pairs in a bin at one time
  // have sum u = 0: C_xx = -1 / (N_b - 1) for uncorrelated velocities (the documented bias).
  // N_b ~ 50 here: C ~ -0.02, averaged over the 30 dx bins of 9 central bins it is known to
  // ~1e-3 (~1e5 pairs per dx bin).
  double c = 0;
  int m = 0;
  for (int b = 5; b < 14; ++b)
    for (int k = 0; k < st.pair_bins(); ++k, ++m)
      c += r.at("velocity_correlation/Cxx").values[b * st.pair_bins() + k];
  const double nb = e.particles / double(sc.bins);
  EXPECT_NEAR(c / m, -1 / (nb - 1), 0.003);
}

// A symmetric Pareto tail, P(u) ~ |u|^-7 beyond u_m = 0.816 sigma: the fit must find 7.
TEST(ChannelStatistics, PowerLawTailIsRecovered) {
  const EngineConfig e = box(2000, 50, 10);
  StatsConfig sc;
  sc.bins = 1;
  sc.mean = FluctuationMean::bin_time_averaged;  // the distribution has mean 0 by construction
  sc.pair_range = 0.5;
  ChannelStatistics st(sc, e);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> uni(0, 1);
  std::normal_distribution<double> gauss(0, 1);
  constexpr double kAlpha = 7;
  feed(st, e, 1000, rng, [&](Snapshot& s) {
    for (int i = 0; i < e.particles; ++i) {
      // |u| = u_m U^(-1/(alpha-1)): survival (u_m / u)^(alpha-1), density ~ u^-alpha.
      const double a = std::pow(1 - uni(rng), -1 / (kAlpha - 1));
      s.vx[i] = uni(rng) < 0.5 ? -a : a;
      s.vy[i] = gauss(rng);
    }
  });
  const Results r(st.results());
  for (const char* side : {"x_pos", "x_neg"}) {
    const double alpha = r(std::string("tails/alpha_") + side);
    const double err = r(std::string("tails/alpha_") + side + "_err");
    const double chi2 = r(std::string("tails/chi2_") + side);
    if (verbose())
      std::printf("%s alpha %.3f +- %.3f chi2 %.2f range %.2f-%.2f\n", side, alpha, err, chi2,
                  r.at(std::string("tails/range_") + side).values[0],
                  r.at(std::string("tails/range_") + side).values[1]);
    // 3 sigma of the fit's own error; the bin-centre approximation biases alpha by < 0.02.
    EXPECT_NEAR(alpha, kAlpha, 3 * err + 0.02) << side;
    EXPECT_LT(err, 0.5) << side;  // a usable measurement, not a vacuous pass
    // A true power law is a straight line: chi2/dof ~ 1 +- 0.5 for ~10-20 points.
    EXPECT_LT(chi2, 2.0) << side;
    EXPECT_GE(r.at(std::string("tails/range_") + side).values[0], 2.5 - 0.2);
    // Over-populated against a Gaussian over the same range, by many errors.
    EXPECT_GT(r(std::string("tails/alpha_gaussian_") + side) - alpha, 5 * err) << side;
  }
  // The maximum-likelihood reading stored in run.h5 finds the same exponent: 4 of its bootstrap
  // errors (u_min re-selected in each resample), and prefers the power law to both alternatives.
  for (const char* side : {"x_pos", "x_neg"}) {
    const std::string t = std::string("tails/mle_") + side + "/";
    const double alpha = r(t + "alpha"), err = r(t + "alpha_err");
    if (verbose())
      std::printf(
          "MLE %s alpha %.3f +- %.3f (Fisher %.3f) u_min %.2f n %.0f lr_exp %.1f "
          "lr_str %.1f\n",
          side, alpha, err, r(t + "alpha_err_fisher"), r(t + "u_min"), r(t + "tail_count"),
          r(t + "lr_exponential"), r(t + "lr_stretched"));
    EXPECT_NEAR(alpha, kAlpha, 4 * err) << side;
    EXPECT_GT(err, 0) << side;
    EXPECT_LT(err, 0.5) << side;
    EXPECT_GT(r(t + "lr_exponential"), 0) << side;
    EXPECT_GT(r(t + "lr_stretched"), 0) << side;
    EXPECT_LT(r(t + "p_stretched"), 0.01) << side;
    // Every u_min of the grid above the Pareto's start sees the same exponent (5 Fisher errors:
    // 26 checks, and neighbouring u_min share their counts).
    const auto& au = r.at(t + "alpha_umin").values;
    const auto& au_err = r.at(t + "alpha_umin_err").values;
    for (std::size_t j = 0; j < au.size(); ++j)
      if (std::isfinite(au[j])) {
        EXPECT_NEAR(au[j], kAlpha, 5 * au_err[j]) << side << " " << j;
      }
  }
  // Far from Gaussian: the L1 distance is many times its noise level.
  EXPECT_GT(r("gaussianity/l1_x"), 10 * r("gaussianity/l1_noise_x"));
  EXPECT_LT(r("gaussianity/l1_y"), 1.5 * r("gaussianity/l1_noise_y"));
}

// The u / sigma histograms of a Maxwellian reach +-15 sigma in fine bins; the stored densities on
// widening bins integrate to 1 minus the outside fraction and are the fine counts summed over the
// same edges; the maximum-likelihood reader never prefers a power law for it; timing printed.
TEST(ChannelStatistics, GaussianFillsTheWideHistogramAndIsNoPowerLaw) {
  const EngineConfig e = box(1000, 40, 31);
  StatsConfig sc;
  sc.pair_range = 1;  // correlations are not under test here
  ChannelStatistics st(sc, e);
  std::mt19937_64 rng(13);
  std::normal_distribution<double> gauss(0, 1);
  constexpr int kSamples = 1000;  // 1e6 draws in all, ~5.6e4 per bin
  feed(st, e, kSamples, rng, [&](Snapshot& s) {
    for (int i = 0; i < e.particles; ++i) s.vx[i] = 2 + gauss(rng), s.vy[i] = gauss(rng);
  });
  const auto t0 = std::chrono::steady_clock::now();
  const Results r(st.results());
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("results() with the MLE tails of %d bins x 4 sides, bootstrap %d: %.3f s\n", sc.bins,
              sc.tail_bootstrap, seconds);
  const auto& edges = r.at("vdf/edges_u").values;
  const auto& fine = r.at("vdf/edges_u_fine").values;
  ASSERT_EQ(fine.size(), std::size_t(sc.u_hist_bins + 1));
  EXPECT_DOUBLE_EQ(fine.front(), -15);
  EXPECT_NEAR(fine.back(), 15, 1e-12);
  const std::size_t nw = edges.size() - 1, nf = fine.size() - 1;
  for (const char* comp : {"ux", "uy"}) {
    const std::string c = comp;
    const auto& p = r.at("vdf/" + c).values;
    const auto& counts = r.at("vdf/" + c + "_counts").values;
    ASSERT_EQ(counts.size(), std::size_t(sc.bins) * (nf + 2));
    for (int b = 0; b < sc.bins; ++b) {
      const double* n = counts.data() + std::size_t(b) * (nf + 2);
      double total = 0, beyond6 = 0;
      for (std::size_t k = 0; k < nf + 2; ++k) total += n[k];
      for (std::size_t k = 0; k < nf; ++k)
        if (std::abs(0.5 * (fine[k] + fine[k + 1])) > 6) beyond6 += n[k + 1];
      // P(|u| > 6 sigma) = 2e-9: no count among 5.6e4 (nor under/overflow at 15 sigma).
      EXPECT_EQ(beyond6 + n[0] + n[nf + 1], 0) << c << " bin " << b;
      double integral = 0;
      std::size_t f = 0;
      for (std::size_t j = 0; j < nw; ++j) {
        const double w = edges[j + 1] - edges[j];
        integral += p[b * nw + j] * w;
        double sum = 0;  // the fine bins inside this wide one
        while (f < nf && fine[f + 1] <= edges[j + 1] + 1e-9) sum += n[1 + f++];
        EXPECT_NEAR(p[b * nw + j], sum / (total * w), 1e-12 * (1 + p[b * nw + j]));
      }
      EXPECT_EQ(f, nf);
      EXPECT_NEAR(integral, 1 - r("vdf/" + c + "_outside", b), 1e-12);
    }
  }
  // A refit from the stored fine counts (what a user of run.h5 can do) gives the stored MLE
  // exactly; its time, 18 bins x 4 sides with the default bootstrap, is printed.
  {
    std::vector<double> side_edges(fine.begin() + long(nf / 2), fine.end());
    std::vector<double> side(nf / 2);
    double fit_seconds = 0;
    for (const char* comp : {"x", "y"})
      for (int sign : {+1, -1}) {
        const std::string c = comp;
        const auto& counts = r.at("vdf/u" + c + "_counts").values;
        const std::string t = "tails/mle_" + c + (sign > 0 ? "_pos/" : "_neg/");
        for (int b = 0; b < sc.bins; ++b) {
          const double* n = counts.data() + std::size_t(b) * (nf + 2);
          for (std::size_t k = 0; k < nf / 2; ++k)
            side[k] = sign > 0 ? n[nf / 2 + k + 1] : n[nf / 2 - k];
          const auto f0 = std::chrono::steady_clock::now();
          const TailMleFit f = fit_tail_mle(side_edges, side, sign > 0 ? n[nf + 1] : n[0]);
          fit_seconds +=
              std::chrono::duration<double>(std::chrono::steady_clock::now() - f0).count();
          if (std::isnan(f.alpha)) {
            EXPECT_TRUE(std::isnan(r(t + "alpha", b))) << t << b;
            continue;
          }
          EXPECT_EQ(f.alpha, r(t + "alpha", b)) << t << b;
          EXPECT_EQ(f.u_min, r(t + "u_min", b)) << t << b;
        }
      }
    std::printf("fit_tail_mle alone, %d bins x 4 sides, bootstrap %d: %.3f s\n", sc.bins,
                TailMleOptions{}.bootstrap, fit_seconds);
  }
  // The maximum-likelihood reading: refused, or the power law not significantly better than the
  // stretched exponential (which decays more like the Gaussian). Above u_min = 2, 2.5, 3 sigma
  // the exponent agrees with the Gaussian curve within 4 Fisher errors (216 checks at a fixed
  // seed; neighbouring u_min share their counts).
  const auto& grid = r.at("tails/mle_umin").values;
  const auto& gauss_alpha = r.at("tails/mle_alpha_umin_gaussian").values;
  for (const char* side : {"x_pos", "x_neg", "y_pos", "y_neg"}) {
    const std::string t = std::string("tails/mle_") + side + "/";
    for (int b = 0; b < sc.bins; ++b) {
      const double alpha = r(t + "alpha", b);
      if (verbose())
        std::printf("bin %d %s alpha %.2f +- %.2f u_min %.1f n %.0f lr_str %.2f p %.3f\n", b, side,
                    alpha, r(t + "alpha_err", b), r(t + "u_min", b), r(t + "tail_count", b),
                    r(t + "lr_stretched", b), r(t + "p_stretched", b));
      if (!std::isnan(alpha)) {
        EXPECT_TRUE(r(t + "lr_stretched", b) < 0 || r(t + "p_stretched", b) > 0.01)
            << side << " bin " << b;
      }
      const auto& au = r.at(t + "alpha_umin").values;
      const auto& au_err = r.at(t + "alpha_umin_err").values;
      for (std::size_t j = 0; j < 3; ++j)
        EXPECT_NEAR(au[b * grid.size() + j], gauss_alpha[j], 4 * au_err[b * grid.size() + j])
            << side << " bin " << b << " u_min " << grid[j];
    }
  }
}

TEST(TailFit, WideningBinsAreSymmetricFineInTheCoreAndGrowing) {
  for (int hb : {300, 301, 81}) {
    const double x_max = hb == 81 ? 8 : 15, h = 2 * x_max / hb;
    const std::vector<int> w = widening_bins(hb, x_max, 3, 1.12);
    ASSERT_GE(w.size(), 3u);
    EXPECT_EQ(w.front(), 0);
    EXPECT_EQ(w.back(), hb);
    const std::size_t n = w.size() - 1;
    int last = 0;
    for (std::size_t j = 0; j < n; ++j) {
      const int width = w[j + 1] - w[j];
      EXPECT_GT(width, 0);
      EXPECT_EQ(width, w[n - j] - w[n - j - 1]) << "mirror-symmetric, hb " << hb;
      const double lo = -x_max + w[j] * h;
      if (lo >= 0 && lo + h / 2 < 3) {
        EXPECT_EQ(width, 1) << "fine core, hb " << hb;
      }
      // Outward the widths never shrink, and grow by at most the rounding of 12 % (the last bin
      // may hold a remainder of up to half a width more).
      if (lo >= 0 && j + 1 < n) {
        EXPECT_GE(width, last);
        EXPECT_LE(width, std::max(last + 1, int(std::ceil(1.12 * last + 1)))) << hb;
      }
      if (lo >= 0) last = width;
    }
  }
  // The default histogram: ~0.1 sigma fine bins to 3 sigma, ~20 wide ones per side beyond.
  const std::vector<int> w = widening_bins(300, 15, 3, 1.12);
  EXPECT_GT(w.size(), 2 * 30u + 2 * 10);
  EXPECT_LT(w.size(), 2 * 30u + 2 * 40);
}

TEST(TailMle, GaussianCurveMatchesADirectMaximisation) {
  // The exponent fit_power_law_at gives for exact N(0,1) bin probabilities above u_min (Newton)
  // against a brute-force scan of the same binned likelihood built from tail_bin_probability.
  std::vector<double> edges, p;
  for (int k = 0; k <= 150; ++k) edges.push_back(0.1 * k);
  for (int k = 0; k < 150; ++k) p.push_back(gaussian_bin_probability(edges[k], edges[k + 1]));
  const double beyond = 0.5 * std::erfc(15 / std::sqrt(2.0));
  for (double u_min : {2.0, 3.0, 4.0, 6.0}) {
    const PowerLawAt a = fit_power_law_at(edges, p, beyond, u_min, 0);
    EXPECT_NEAR(a.u_min, u_min, 1e-9);
    const std::size_t first = std::size_t(std::lround(u_min / 0.1));
    const auto loglik = [&](double alpha) {
      double s = 0;
      for (std::size_t k = first; k < 150; ++k)
        s += p[k] * std::log(tail_bin_probability(TailModel::power_law, alpha, edges[first],
                                                  edges[k], edges[k + 1]));
      return s + beyond * std::log(tail_bin_probability(TailModel::power_law, alpha, edges[first],
                                                        15, INFINITY));
    };
    double best = 1.5, best_l = loglik(best);
    for (double alpha = 1.5; alpha < 80; alpha += 1e-3)
      if (const double l = loglik(alpha); l > best_l) best = alpha, best_l = l;
    EXPECT_NEAR(a.alpha, best, 2e-3) << "u_min " << u_min;  // the scan's step
    // Above a large u_min, u - u_min is nearly exponential with rate u_min, and a power law's
    // alpha - 1 = 1 / E ln(u / u_min) ~ u_min^2: the curve rises with u_min.
    EXPECT_GT(a.alpha, u_min * u_min) << "u_min " << u_min;
  }
}

TEST(TailFit, ExactPowerLawCountsAndRefusal) {
  constexpr int kBins = 81;
  constexpr double kMax = 8;
  const double h = 2 * kMax / kBins;
  std::vector<double> counts(kBins);
  for (int k = 0; k < kBins; ++k) {
    const double x = std::abs(-kMax + (k + 0.5) * h);
    counts[k] = 1e6 * std::pow(std::max(x, 0.5), -5.5);
  }
  const TailFit f = fit_power_tail(counts.data(), kBins, kMax, +1, 2.5, 10, 4);
  // Exact counts at the bin centres: the line is exact, only round-off remains.
  EXPECT_NEAR(f.alpha, 5.5, 1e-9);
  EXPECT_NEAR(f.chi2_per_dof, 0, 1e-12);
  EXPECT_NEAR(f.from, 2.5 - 0.5 * h + h * 0.0, h);
  // Counts fall below 10 at x = (1e6 / 10)^(1/5.5) = 8.1: the range runs to the histogram edge.
  EXPECT_NEAR(f.to, kMax, 1e-12);
  // With a threshold of 1e4 counts only x < 3.5 qualifies: 4 bins; with min_points 5: refused.
  const TailFit g = fit_power_tail(counts.data(), kBins, kMax, -1, 2.5, 1e4, 5);
  EXPECT_TRUE(std::isnan(g.alpha)) << g.alpha << " with " << g.points << " points";
}

// ---------------------------------------------------------------------------------------------
// A prescribed mean profile U_x(y) = a + b y plus Gaussian noise, in each fluctuation mode.

struct ProfileCase {
  FluctuationMean mode;
};
class Profiles : public ::testing::TestWithParam<FluctuationMean> {};

TEST_P(Profiles, MeanProfileAndTemperatureRecovered) {
  const FluctuationMean mode = GetParam();
  const EngineConfig e = box(900, 40, 31);
  StatsConfig sc;
  sc.mean = mode;
  sc.pair_range = 1;
  ChannelStatistics st(sc, e);
  std::mt19937_64 rng(3);
  constexpr double a = 2, slope = 0.5, sx = 1.5, sy = 0.7;
  std::normal_distribution<double> gauss(0, 1);
  constexpr int kSamples = 1000;
  feed(st, e, kSamples, rng, [&](Snapshot& s) {
    for (int i = 0; i < e.particles; ++i) {
      s.vx[i] = a + slope * s.y[i] + sx * gauss(rng);
      s.vy[i] = sy * gauss(rng);
    }
  });
  const Results r(st.results());
  const double h = e.width / sc.bins;
  // Variance of c_x within a bin: noise plus the spread of U across the bin, slope^2 h^2 / 12.
  const double within = sx * sx + slope * slope * h * h / 12;
  // Whole-channel Q(t) fluctuates by var(c_x) / N (var over the channel: noise + slope^2 W^2/12).
  const double var_q = (sx * sx + slope * slope * e.width * e.width / 12) / e.particles;
  const double nu_expected = e.particles * kPi / 4 / (e.length * e.width);
  for (int b = 0; b < sc.bins; ++b) {
    const double yc = (b + 0.5) * h;
    // 4 sigma of the block errors: 18 bins x several checks pass by design at a fixed seed.
    EXPECT_NEAR(r("profiles/Ux", b), a + slope * yc, 4 * r("profiles/Ux_err", b)) << b;
    EXPECT_NEAR(r("profiles/Uy", b), 0, 4 * r("profiles/Uy_err", b)) << b;
    EXPECT_NEAR(r("profiles/nu", b), nu_expected, 4 * r("profiles/nu_err", b)) << b;
    const double visits = r("profiles/nu", b) * e.length * h / (kPi / 4) * kSamples;
    double txx = within;
    if (mode == FluctuationMean::bin_instantaneous)
      txx *= 1 - kSamples / visits;  // sum (c - mean)^2 over N_b disks = (N_b - 1) s^2
    if (mode == FluctuationMean::channel_instantaneous) txx += var_q;
    EXPECT_NEAR(r("profiles/Txx", b), txx, 4 * r("profiles/Txx_err", b)) << b;
    EXPECT_NEAR(r("profiles/Tyy", b), sy * sy, 4 * r("profiles/Tyy_err", b)) << b;
    // The distributions are centred in every mode: mean of u_x / sigma from the histogram is 0
    // to 1 / sqrt(visits) ~ 0.005 (plus < 0.01 from the early running mean in channel mode).
    const auto& p = r.at("vdf/ux").values;
    const auto& edges = r.at("vdf/edges_u").values;
    const std::size_t nw = edges.size() - 1;
    double mean = 0;
    for (std::size_t k = 0; k < nw; ++k)
      mean += 0.5 * (edges[k] + edges[k + 1]) * p[b * nw + k] * (edges[k + 1] - edges[k]);
    EXPECT_NEAR(mean, 0, 0.02) << b;
  }
  // Mode recorded in the results.
  EXPECT_EQ(r("sampling/fluctuation_mean"), double(int(mode)));
}

INSTANTIATE_TEST_SUITE_P(AllModes, Profiles,
                         ::testing::Values(FluctuationMean::bin_instantaneous,
                                           FluctuationMean::bin_time_averaged,
                                           FluctuationMean::channel_instantaneous));

// ---------------------------------------------------------------------------------------------
// Pair and velocity correlations.

TEST(ChannelStatistics, IdealGasHasUnitPairCorrelation) {
  const EngineConfig e = box(900, 40.7, 31);
  StatsConfig sc;     // R = 20 d, 0.1 d: 200 dx bins in 18 bins
  sc.pair_every = 1;  // every sample, for the statistical bands below
  ChannelStatistics st(sc, e);
  std::mt19937_64 rng(8);
  feed(st, e, 300, rng, [&](Snapshot&) {});
  const Results r(st.results());
  const auto& g = r.at("pair_correlation/g").values;
  const auto& err = r.at("pair_correlation/g_err").values;
  double chi2 = 0, sum = 0;
  for (std::size_t k = 0; k < g.size(); ++k) {
    chi2 += (g[k] - 1) * (g[k] - 1) / (err[k] * err[k]);
    sum += g[k];
  }
  const double n = double(g.size());
  if (verbose()) std::printf("ideal gas: chi2/n %.3f, mean g - 1 = %.2e\n", chi2 / n, sum / n - 1);
  // For uniform positions the pair indicators are pairwise independent, so the counts are
  // binomial ~ Poisson and chi2 / n = 1 +- sqrt(2 / 3600) = 0.024: 0.1 is a 4 sigma band.
  EXPECT_NEAR(chi2 / n, 1, 0.1);
  // Binomial N_b (N disks in the box): E N_b (N_b - 1) = <N_b>^2 (1 - 1/N), so the mean over dx
  // is 1 - 1/900. It is known to ~4e-4 (1200 pairs per bin and sample, 5400 of them): 3 sigma.
  // A normalisation by N_b^2 - N_b per sample would give 1, one by sum N_b^2 1 - 1/N_b = 0.98.
  EXPECT_NEAR(sum / n, 1 - 1.0 / e.particles, 0.0012);
}

TEST(ChannelStatistics, LatticeRowPeaksAtTheSpacing) {
  const EngineConfig e = box(20, 31, 2);
  StatsConfig sc;
  sc.bins = 2;
  sc.pair_range = 12;
  ChannelStatistics st(sc, e);
  constexpr double kSpacing = 1.55;
  st.begin(0);
  for (int t = 1; t <= 10; ++t) {
    Snapshot s = empty_snapshot(e, t, 20);
    for (int i = 0; i < 20; ++i) s.x[i] = 0.3 + kSpacing * i, s.y[i] = 0.5, s.vx[i] = i % 3;
    st.sample(s);
  }
  const Results r(st.results());
  const auto& g = r.at("pair_correlation/g").values;
  const int nd = st.pair_bins();
  ASSERT_EQ(nd, 120);
  // Every disk has one neighbour at each multiple k a (k a < 12): 20 pairs per sample and k;
  // the ideal-gas count per dx bin is N^2 ddx / L, so g = 20 L / (ddx 20^2).
  const double peak = e.length / (0.1 * 20);
  int best = 0;
  for (int k = 0; k < nd; ++k) {
    if (g[k] > g[best]) best = k;
    bool near_multiple = false;
    for (int m = 1; m * kSpacing < 12; ++m)
      near_multiple |= std::abs((k + 0.5) * 0.1 - m * kSpacing) < 0.1;
    if (!near_multiple) {
      EXPECT_EQ(g[k], 0) << "dx bin " << k;
    }
  }
  EXPECT_EQ(best, 15);  // [1.5, 1.6) holds the spacing
  EXPECT_NEAR(g[15], peak, 1e-9 * peak);
  EXPECT_TRUE(std::isnan(g[nd]));  // the empty bin has no pairs: g undefined, not 0
}

TEST(ChannelStatistics, CosineVelocityFieldGivesCosineCorrelation) {
  const EngineConfig e = box(400, 40, 10);
  StatsConfig sc;
  sc.bins = 2;
  sc.mean = FluctuationMean::bin_time_averaged;  // exact centring: no -1/(N_b-1) offset
  sc.pair_every = 1;
  ChannelStatistics st(sc, e);
  std::mt19937_64 rng(21);
  constexpr double kLambda = 10, kA = 2, kB = 0.5, kU = 3;
  const double k = 2 * kPi / kLambda;
  feed(st, e, 200, rng, [&](Snapshot& s) {
    for (int i = 0; i < e.particles; ++i) {
      s.vx[i] = kU + kA * std::cos(k * s.x[i]);
      s.vy[i] = kB * std::sin(k * s.x[i]);
    }
  });
  const Results r(st.results());
  const auto& dx = r.at("velocity_correlation/dx").values;
  const auto& cxx = r.at("velocity_correlation/Cxx").values;
  const auto& cyy = r.at("velocity_correlation/Cyy").values;
  const auto& cxy = r.at("velocity_correlation/Cxy").values;
  const int nd = st.pair_bins();
  double worst = 0;
  for (int b = 0; b < 2; ++b)
    for (int j = 0; j < nd; ++j) {
      // <cos(k x) cos(k x + k dx)> = cos(k dx) / 2 + <cos(2 k x + k dx)> / 2: the second term
      // averages over ~2e4 random pairs per dx bin to ~0.005; 0.03 is 6 sigma.
      const double want = std::cos(k * dx[j]);
      worst = std::max(worst, std::abs(cxx[b * nd + j] - want));
      EXPECT_NEAR(cxx[b * nd + j], want, 0.03) << b << " " << dx[j];
      EXPECT_NEAR(cyy[b * nd + j], want, 0.03) << b << " " << dx[j];
      // Symmetrised: (cos(kx) sin(kx+kdx) + sin(kx) cos(kx+kdx)) / 2 averages to 0.
      EXPECT_NEAR(cxy[b * nd + j], 0, 0.03 * kB / kA * 2) << b << " " << dx[j];
    }
  if (verbose()) std::printf("worst |Cxx - cos| = %.4f\n", worst);
}

// ---------------------------------------------------------------------------------------------
// Block errors of independent samples.

TEST(ChannelStatistics, BlockErrorsShrinkAsInverseRootSamples) {
  const EngineConfig e = box(900, 40, 31);
  StatsConfig sc;
  sc.pair_range = 0.5;
  ChannelStatistics st(sc, e);
  std::mt19937_64 rng(17);
  std::normal_distribution<double> gauss(0, 1);
  const auto maxwell = [&](Snapshot& s) {
    for (int i = 0; i < e.particles; ++i) s.vx[i] = gauss(rng), s.vy[i] = gauss(rng);
  };
  feed(st, e, 400, rng, maxwell);
  const Results early(st.results());
  feed(st, e, 6000, rng, maxwell, 401);
  const Results late(st.results());
  double ratio = 0, calibration = 0;
  for (int b = 0; b < sc.bins; ++b) {
    ratio += early("profiles/Ux_err", b) / late("profiles/Ux_err", b);
    // True standard error of the mean of unit-variance draws: 1 / sqrt(visits).
    const double visits = late("profiles/nu", b) * e.length * e.width / sc.bins / (kPi / 4) * 6400;
    calibration += late("profiles/Ux_err", b) * std::sqrt(visits);
  }
  ratio /= sc.bins;
  calibration /= sc.bins;
  if (verbose()) std::printf("error ratio %.3f (expect 4), calibration %.3f\n", ratio, calibration);
  // Each block error is uncertain by ~1 / sqrt(2 (blocks - 1)) ~ 13-16 %; the ratio of two by
  // ~20 %, its mean over 18 bins by ~5 %: 4 +- 0.6 is a 3 sigma band.
  EXPECT_NEAR(ratio, 4, 0.6);
  EXPECT_NEAR(calibration, 1, 0.12);  // ~3 sigma of the 18-bin mean (~3.5 % each)
}

// ---------------------------------------------------------------------------------------------
// Collision records: segment attribution of the virial, wall stresses, balances.

TEST(ChannelStatistics, CollisionalStressSplitsAlongTheContactSegment) {
  for (const BoundaryY by : {BoundaryY::walls, BoundaryY::periodic}) {
    const EngineConfig e = box(2, 10, 2, 1, by);
    StatsConfig sc;
    sc.bins = 2;  // h = 1
    ChannelStatistics st(sc, e);
    st.begin(0);
    // r_i - r_j = (0.866, 0.5) with i at y = 1.25: j at 0.75, half the segment in each bin.
    CollisionRecord c{CollisionKind::pair, 0,         1,   0.5,  3, 1.25, 0.866, 0.5,
                      0.3 * 0.866,         0.3 * 0.5, 0.1, false};
    st.on_collision(c);
    // Periodic only: i at y = 0.1, j at -0.3 (image of 1.7): 1/4 in bin 0, 3/4 in bin 1.
    CollisionRecord w = c;
    w.y = 0.1;
    w.dy = 0.4;
    w.dx = 0.9165;
    if (by == BoundaryY::periodic) st.on_collision(w);
    CollisionRecord wall{CollisionKind::wall_low, 0, -1, 1.0, 2, 0.5, 0, 0, -0.2, 1.0, 0.05, true};
    st.on_collision(wall);
    Snapshot s = empty_snapshot(e, 2.0, 2);
    s.x = {1, 5};
    s.y = {0.5, 1.5};
    s.vx = {0, 0};
    s.vy = {0, 0};
    st.sample(s);
    const Results r(st.results());
    const double norm = 1 / (e.length * 1.0 * 2.0);  // L h t_s
    double yy0 = 0.5 * c.dy * c.dpy, yy1 = 0.5 * c.dy * c.dpy;
    if (by == BoundaryY::periodic) yy0 += 0.25 * w.dy * w.dpy, yy1 += 0.75 * w.dy * w.dpy;
    EXPECT_DOUBLE_EQ(r("profiles/stress_collisional_yy", 0), yy0 * norm);
    EXPECT_DOUBLE_EQ(r("profiles/stress_collisional_yy", 1), yy1 * norm);
    EXPECT_DOUBLE_EQ(
        r("profiles/stress_collisional_xy", 1),
        (0.5 * c.dx * c.dpy + (by == BoundaryY::periodic ? 0.75 * w.dx * w.dpy : 0)) * norm);
    // Wall at y = 0: pushed outward by dp_y = 1 per L t_s, dragged along +x by 0.2.
    EXPECT_DOUBLE_EQ(r("wall_low/normal_stress"), 1.0 / (e.length * 2.0));
    EXPECT_DOUBLE_EQ(r("wall_low/shear_stress"), 0.2 / (e.length * 2.0));
    EXPECT_DOUBLE_EQ(r("wall_high/normal_stress"), 0.0);
    EXPECT_DOUBLE_EQ(r("momentum_balance"), 0.2 / 2.0 / (2 * 1.0));
    const int collisions = by == BoundaryY::periodic ? 3 : 2;
    EXPECT_DOUBLE_EQ(r("mean_tc_fraction"), 1.0 / collisions);
    EXPECT_DOUBLE_EQ(r("collision_rate"), (2.0 * (collisions - 1) + 1) / 2 / 2.0);
  }
}

// ---------------------------------------------------------------------------------------------
// Checkpoints.

void expect_identical(const std::vector<Observable>& a, const std::vector<Observable>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].path, b[k].path);
    EXPECT_EQ(a[k].shape, b[k].shape);
    ASSERT_EQ(a[k].values.size(), b[k].values.size()) << a[k].path;
    // Bit patterns, so that NaN == NaN and -0 != +0.
    EXPECT_EQ(
        0, std::memcmp(a[k].values.data(), b[k].values.data(), a[k].values.size() * sizeof(double)))
        << a[k].path;
  }
}

TEST(ChannelStatistics, SaveLoadContinuesBitIdentically) {
  const EngineConfig e = box(300, 30, 12);
  StatsConfig sc;
  sc.pair_range = 5;
  sc.mean = FluctuationMean::bin_time_averaged;
  sc.pair_every = 4;  // the cut at 150 falls between two pair samples
  const auto run = [&](ChannelStatistics& st, TimeSeries& ts, int from, int to,
                       std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> gauss(0, 1);
    Counters counters;
    counters.pair_collisions = 100 * from;
    counters.tc_elastic = from;
    for (int k = from; k < to; ++k) {
      // A few collisions per interval, then the snapshot.
      for (int c = 0; c < 5; ++c) {
        const double y = 0.5 + 11 * (gauss(rng) * 0.1 + 0.5);
        st.on_collision({CollisionKind::pair, 0, 1, k + 0.1 * c, 1, y, 0.6, 0.8, 0.3, 0.4,
                         0.01 * std::abs(gauss(rng)), c == 0});
        st.on_collision({c % 2 ? CollisionKind::wall_low : CollisionKind::wall_high, 0, -1,
                         k + 0.1 * c, 1, 0.5, 0, 0, -0.3 + 0.01 * gauss(rng), 0.5, 0.02, false});
      }
      Snapshot s = uniform_snapshot(e, k + 1, rng);
      for (int i = 0; i < e.particles; ++i) s.vx[i] = 5 + gauss(rng), s.vy[i] = gauss(rng);
      st.sample(s);
      counters.pair_collisions += 100;
      counters.tc_elastic += 1;
      ts.sample(s, counters);
    }
  };
  // 300 samples: the block length doubles at 40, 80, 160 samples, after the cut at 150 too.
  ChannelStatistics whole(sc, e);
  TimeSeries whole_ts(e);
  whole.begin(0);
  run(whole, whole_ts, 0, 150, 1);
  run(whole, whole_ts, 150, 300, 2);

  ChannelStatistics first(sc, e);
  TimeSeries first_ts(e);
  first.begin(0);
  run(first, first_ts, 0, 150, 1);
  std::stringstream buf, buf_ts;
  first.save(buf);
  first_ts.save(buf_ts);
  ChannelStatistics resumed(sc, e);
  TimeSeries resumed_ts(e);
  resumed.load(buf);
  resumed_ts.load(buf_ts);
  run(resumed, resumed_ts, 150, 300, 2);
  expect_identical(whole.results(), resumed.results());
  expect_identical(whole_ts.results(), resumed_ts.results());

  // A checkpoint of another configuration is refused.
  StatsConfig other = sc;
  other.bins = 9;
  ChannelStatistics wrong(other, e);
  std::stringstream again(buf.str());
  EXPECT_THROW(wrong.load(again), std::runtime_error);
}

// ---------------------------------------------------------------------------------------------
// Pair correlations at every K-th sample only.

bool is_pair_observable(const std::string& path) {
  return path.starts_with("pair_correlation/") || path.starts_with("velocity_correlation/") ||
         path.starts_with("sampling/pair_");
}

// With K > 1 every other result is that of K = 1, bit for bit, and g is that of the pair
// samples alone: the same estimator over fewer samples, normalised by their own counts.
TEST(ChannelStatistics, PairEverySamplesOnlyThePairsLessOften) {
  const EngineConfig e = box(900, 40.7, 31);
  StatsConfig every, third, alone;
  every.pair_every = alone.pair_every = 1;
  third.pair_every = 3;
  ChannelStatistics st_every(every, e), st_third(third, e), st_alone(alone, e);
  for (ChannelStatistics* st : {&st_every, &st_third, &st_alone}) st->begin(0);
  std::mt19937_64 rng(31);
  std::normal_distribution<double> gauss(0, 1);
  constexpr int kSamples = 100;  // not a multiple of 3: pair samples 0, 3, ..., 99
  for (int k = 0; k < kSamples; ++k) {
    Snapshot s = uniform_snapshot(e, k + 1, rng);
    for (int i = 0; i < e.particles; ++i) s.vx[i] = 2 + gauss(rng), s.vy[i] = gauss(rng);
    st_every.sample(s);
    st_third.sample(s);
    if (k % 3 == 0) st_alone.sample(s);
  }
  EXPECT_EQ(st_third.pair_every(), 3);
  EXPECT_EQ(st_third.pair_samples(), 34u);
  EXPECT_EQ(st_every.pair_samples(), std::uint64_t(kSamples));
  const std::vector<Observable> a = st_every.results(), b = st_third.results();
  ASSERT_EQ(a.size(), b.size());
  std::vector<Observable> a_rest, b_rest;
  for (std::size_t k = 0; k < a.size(); ++k)
    if (!is_pair_observable(a[k].path)) a_rest.push_back(a[k]), b_rest.push_back(b[k]);
  expect_identical(a_rest, b_rest);
  const Results third_r(b), alone_r(st_alone.results());
  EXPECT_EQ(third_r("sampling/pair_samples"), 34);
  EXPECT_EQ(third_r("sampling/pair_every"), 3);
  const auto& g = third_r.at("pair_correlation/g").values;
  const auto& g_alone = alone_r.at("pair_correlation/g").values;
  const auto& err = third_r.at("pair_correlation/g_err").values;
  const auto& err_alone = alone_r.at("pair_correlation/g_err").values;
  ASSERT_EQ(g.size(), g_alone.size());
  EXPECT_EQ(0, std::memcmp(g.data(), g_alone.data(), g.size() * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(err.data(), err_alone.data(), err.size() * sizeof(double)));
  // An ideal gas still: mean g over all dx bins = 1 - 1/N to its counting error (1e-3 here).
  double sum = 0;
  for (double v : g) sum += v;
  EXPECT_NEAR(sum / double(g.size()), 1 - 1.0 / e.particles, 3e-3);
  // C over the same pairs, normalised by the bin's variance over all samples: near the pair
  // samples' own, and 0 for independent velocities.
  const auto& cxx = third_r.at("velocity_correlation/Cxx").values;
  const auto& cxx_alone = alone_r.at("velocity_correlation/Cxx").values;
  double worst = 0, mean = 0;
  for (std::size_t k = 0; k < cxx.size(); ++k) {
    worst = std::max(worst, std::abs(cxx[k] - cxx_alone[k]));
    mean += cxx[k];
  }
  EXPECT_LT(worst, 0.02);
  // bin_instantaneous: pairs of a bin at one sample have sum u = 0, C ~ -1 / (N_b - 1) = -0.02.
  EXPECT_NEAR(mean / double(cxx.size()), -1.0 / (e.particles / 18.0 - 1), 0.01);
}

// The automatic K keeps about kPairPartners partners per disk and sample.
TEST(ChannelStatistics, AutomaticPairEveryFollowsThePartnersPerDisk) {
  const auto every = [](int n, double nu, double width, StatsConfig sc = {}) {
    const EngineConfig e = box(n, kPi * n / (4 * nu * width), width);
    return ChannelStatistics(sc, e).pair_every();
  };
  EXPECT_EQ(every(900, 0.56, 31), 12);  // the paper's channel: 24.6 partners
  EXPECT_EQ(every(6000, 0.2, 31), 4);   // 8.8
  EXPECT_EQ(every(900, 0.015, 31), 1);  // dilute: 0.66
  StatsConfig near;
  near.pair_range = 2;
  EXPECT_EQ(every(900, 0.56, 31, near), 1);  // 2.5
  StatsConfig fixed;
  fixed.pair_every = 7;
  EXPECT_EQ(every(900, 0.56, 31, fixed), 7);
  fixed.pair_every = -1;
  EXPECT_THROW(every(900, 0.56, 31, fixed), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// Steady-state detector on synthetic series.

TEST(TimeSeries, SteadyStateDetector) {
  std::mt19937_64 rng(4);
  std::normal_distribution<double> gauss(0, 1);
  std::vector<double> t, relax, drift, noise;
  for (int k = 0; k < 1000; ++k) {
    t.push_back(k);
    const double n = 0.1 * gauss(rng);
    relax.push_back(10 * (1 - std::exp(-k / 50.0)) + n);
    drift.push_back(0.002 * k + n);
    noise.push_back(n);
  }
  // Window 300 -> blocks of 30 samples, block-mean noise 0.1 / sqrt(30) = 0.018, tolerance
  // t_9(3 sigma) x 0.018 x 1.05 = 4.0 x 0.019 = 0.076: 10 exp(-t/50) falls below it at t = 244.
  const auto s = steady_since_series(t, t, relax, 300);
  ASSERT_TRUE(s.has_value());
  EXPECT_GT(*s, 200);
  EXPECT_LT(*s, 320);
  // A drift of 0.002 per sample is 0.06 per block: slope 10 sigma over the window.
  EXPECT_FALSE(steady_since_series(t, t, drift, 300).has_value());
  // Pure noise: steady from (nearly) the start; two consecutive 3 sigma blocks are a 1e-5 event.
  const auto n = steady_since_series(t, t, noise, 300);
  ASSERT_TRUE(n.has_value());
  EXPECT_LT(*n, 30);
  // Too short for the window.
  EXPECT_FALSE(steady_since_series(t, t, noise, 2000).has_value());
}

}  // namespace
}  // namespace gpf
