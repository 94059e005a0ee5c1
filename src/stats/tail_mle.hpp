#pragma once
// Maximum-likelihood reading of one tail of a velocity histogram, as Clauset, Shalizi & Newman
// (SIAM Review 51, 661, 2009) read heavy tails, for binned data: a power law P(u) ~ u^-alpha
// above u_min, u_min chosen where the fitted law is closest to the counts (Kolmogorov-Smirnov
// distance), the exponent's error from a bootstrap that redoes the whole fit, and
// likelihood-ratio tests (Vuong's, for models that are not nested) of the power law against an
// exponential exp(-lambda u) and against the stretched exponential exp(-b u^{3/2}) that kinetic
// theory predicts for the high-velocity tail of driven granular gases (van Noije & Ernst 1998).
//
// The counts are of u in bins [edges[i], edges[i+1]) of one side of the distribution (u > 0,
// e.g. u / sigma), plus the counts beyond the last edge (overflow). Each model is fitted to the
// counts at and above u_min with the exact probability of each bin under the model, conditioned
// on u >= u_min, so that neither the bin widths nor the last, open bin bias the exponent.
#include <cstdint>
#include <span>

namespace gpf {

enum class TailModel { power_law, exponential, stretched_exponential };

struct TailMleOptions {
  double min_tail_count = 50;  // u_min candidates leave at least this many counts above them
  int min_tail_bins = 3;       // ... in at least this many bins with counts
  // u_min candidates are the edges in [u_min_lo, u_min_hi]: below ~1.5 sigma the body is no
  // tail, beyond ~8 sigma no run has the counts; the grid keeps the search (and each bootstrap
  // resample, which redoes it) short.
  double u_min_lo = 1.5, u_min_hi = 8;
  int bootstrap = 200;  // resamples for the error of alpha (0: none)
  // No bootstrap below this many tail counts: alpha_err is then the Fisher error alone.
  double bootstrap_min_count = 100;
  std::uint64_t seed = 1;  // of the bootstrap: the same counts give the same errors
};

struct TailMleFit {
  bool ok = false;                  // false: too few counts for any u_min (every other field NaN)
  double u_min = 0;                 // lower edge of the fitted range
  double tail_count = 0;            // counts at and above u_min
  double alpha = 0, alpha_err = 0;  // P(u) ~ u^-alpha; alpha_err: bootstrap standard deviation
                                    // (u_min re-selected in each resample), NaN if not run
  double alpha_err_fisher = 0;      // 1 / sqrt(observed Fisher information) at the chosen u_min
  double ks = 0;                    // Kolmogorov-Smirnov distance of the fitted power law, at u_min
  double lambda = 0;                // exponential's rate, fitted over the same range
  double b = 0;                     // stretched exponential's b, fitted over the same range
  // Log-likelihood ratio, power law minus alternative (> 0: the power law describes the counts
  // better), and the two-sided p-value of its sign (Vuong): small p, the sign is significant.
  double lr_exponential = 0, p_exponential = 0;
  double lr_stretched = 0, p_stretched = 0;
};

TailMleFit fit_tail_mle(std::span<const double> edges, std::span<const double> counts,
                        double overflow, const TailMleOptions& options = {});

// The power law fitted above one given u_min (the edge nearest to it): alpha, its error from the
// observed Fisher information, and the counts used. NaN (tail_count the counts) with fewer than
// min_count counts or fewer than two bins with counts above u_min. The counts may be any
// non-negative weights, e.g. exact bin probabilities of a Gaussian (min_count = 0).
struct PowerLawAt {
  double u_min = 0, alpha = 0, alpha_err = 0, tail_count = 0;
};
PowerLawAt fit_power_law_at(std::span<const double> edges, std::span<const double> counts,
                            double overflow, double u_min, double min_count);

// The probability of [lo, hi) under the model with parameter p (alpha, lambda or b), given
// u >= u_min; hi = infinity for the open last bin. Exposed for tests.
double tail_bin_probability(TailModel model, double p, double u_min, double lo, double hi);

}  // namespace gpf
