#pragma once
// Analysis of one histogram of u / sigma: power-law fits of the two tails and distances from the
// unit Gaussian. Pure functions of the counts, so that tests can feed known distributions.
#include <cstddef>
#include <vector>

namespace gpf {

struct TailFit {
  double alpha = 0, alpha_err = 0;  // P(u) ~ |u|^-alpha; NaN if the fit was refused
  double from = 0, to = 0;          // |u| / sigma range of the bins used (outer bin edges)
  double chi2_per_dof = 0;          // of the straight line in log-log, counting errors
  // The exponent the same fit gives for a unit Gaussian over the same bins (exact bin
  // probabilities, same weighting). A Gaussian tail is curved in log-log, so over 2.5-4 sigma
  // it mimics alpha ~ 8-9, close to real power laws (5-7); a tail is over-populated only if
  // alpha is significantly below alpha_gaussian.
  double alpha_gaussian = 0;
  int points = 0;
};

// Fits ln P = c - alpha ln|x| on one side (positive: sign = +1, negative: -1) of a histogram
// with `hist_bins` equal bins over [-x_max, x_max] (counts[k], no under/overflow). The range
// starts at the first bin whose centre has |x| >= start and runs outward up to (excluding) the
// first bin with fewer than min_count counts, so that every point has a relative counting error
// below 1 / sqrt(min_count). Least squares weighted by the counts (var ln n = 1 / n). Refused
// (alpha = NaN) with fewer than min_points bins. alpha_err is the weighted-LS error scaled up by
// sqrt(chi2 / dof) when that exceeds 1, so that a curved tail (e.g. a Gaussian) or correlated
// counts do not pretend to a precise exponent.
TailFit fit_power_tail(const double* counts, int hist_bins, double x_max, int sign, double start,
                       double min_count, int min_points);

// Standard normal probability of [a, b].
double gaussian_bin_probability(double a, double b);

struct GaussianDistance {
  double l1 = 0;        // sum over bins (and both overflows) of |f_k - pi_k|, in [0, 2]
  double l1_noise = 0;  // ~its expectation for n independent Gaussian draws:
                        // sum_k sqrt(2 pi_k (1 - pi_k) / (pi n)) (mean |normal| per bin)
  double kl = 0;        // sum f_k ln(f_k / pi_k) over the bins with counts (in nats)
};

// Distance of the histogram (bins over [-x_max, x_max] plus the under- and overflow counts)
// from the standard normal; pi_k are exact bin probabilities of N(0, 1).
GaussianDistance gaussian_distance(const double* counts, int hist_bins, double x_max,
                                   double underflow, double overflow);

}  // namespace gpf

namespace gpf {

// The bins the stored densities are written on, as indices into the hist_bins + 1 edges of the
// uniform fine histogram over [-x_max, x_max]: every fine bin while |x| < fine_until, then
// widths growing by the factor `growth` per bin (each a whole number of fine bins, the last one
// absorbing a remainder under half a width), mirror-symmetric about 0. The fine bins keep the
// core's shape; the wide ones keep several counts per bin far into the tails, where the fine
// bins hold 0 or 1.
std::vector<int> widening_bins(int hist_bins, double x_max, double fine_until, double growth);

}  // namespace gpf
