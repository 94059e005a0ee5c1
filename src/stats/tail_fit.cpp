#include "stats/tail_fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace gpf {
namespace {

struct Line {
  double slope = 0, chi2 = 0, sxx = 0;
};

// Weighted least squares y = a + b x.
Line weighted_line(const std::vector<double>& x, const std::vector<double>& y,
                   const std::vector<double>& w) {
  double sw = 0, sx = 0, sy = 0;
  for (std::size_t k = 0; k < x.size(); ++k) sw += w[k], sx += w[k] * x[k], sy += w[k] * y[k];
  const double mx = sx / sw, my = sy / sw;
  Line l;
  double sxy = 0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    l.sxx += w[k] * (x[k] - mx) * (x[k] - mx);
    sxy += w[k] * (x[k] - mx) * (y[k] - my);
  }
  l.slope = sxy / l.sxx;
  for (std::size_t k = 0; k < x.size(); ++k) {
    const double r = y[k] - (my + l.slope * (x[k] - mx));
    l.chi2 += w[k] * r * r;
  }
  return l;
}

}  // namespace

double gaussian_bin_probability(double a, double b) {
  // Upper-tail form for b > 0 keeps precision far out in the tail.
  const auto q = [](double x) { return 0.5 * std::erfc(x / std::numbers::sqrt2); };
  return a >= 0 ? q(a) - q(b) : (b <= 0 ? q(-b) - q(-a) : 1 - q(b) - q(-a));
}

TailFit fit_power_tail(const double* counts, int hist_bins, double x_max, int sign, double start,
                       double min_count, int min_points) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  TailFit f;
  f.alpha = f.alpha_err = f.from = f.to = f.chi2_per_dof = f.alpha_gaussian = kNaN;
  const double h = 2 * x_max / hist_bins;
  // Bin k covers [-x_max + k h, -x_max + (k + 1) h]; walk outward from the centre.
  std::vector<double> lx, ly, w;
  double from = kNaN, to = kNaN;
  for (int step = 0; step < hist_bins; ++step) {
    const int k = sign > 0 ? hist_bins / 2 + step : (hist_bins - 1) / 2 - step;
    if (k < 0 || k >= hist_bins) break;
    const double centre = -x_max + (k + 0.5) * h;
    const double ax = std::abs(centre);
    if (sign * centre <= 0 || ax < start) continue;
    const double n = counts[k];
    if (n < min_count) break;
    if (lx.empty()) from = ax - h / 2;
    to = ax + h / 2;
    lx.push_back(std::log(ax));
    ly.push_back(std::log(n));  // ln P = ln n + const: the constant does not change the slope
    w.push_back(n);
  }
  f.points = int(lx.size());
  if (f.points < min_points || f.points < 3) return f;
  const Line l = weighted_line(lx, ly, w);
  f.chi2_per_dof = l.chi2 / (f.points - 2);
  f.alpha = -l.slope;
  f.alpha_err = std::sqrt(1 / l.sxx) * std::sqrt(std::max(1.0, f.chi2_per_dof));
  f.from = from;
  f.to = to;
  // The same fit on exact Gaussian bin probabilities (weights ~ expected counts).
  std::vector<double> gy(f.points), gw(f.points);
  for (int k = 0; k < f.points; ++k) {
    const double ax = std::exp(lx[k]);
    gw[k] = gaussian_bin_probability(ax - h / 2, ax + h / 2);
    gy[k] = std::log(gw[k]);
  }
  f.alpha_gaussian = -weighted_line(lx, gy, gw).slope;
  return f;
}

GaussianDistance gaussian_distance(const double* counts, int hist_bins, double x_max,
                                   double underflow, double overflow) {
  double n = underflow + overflow;
  for (int k = 0; k < hist_bins; ++k) n += counts[k];
  GaussianDistance d;
  if (n <= 0) {
    d.l1 = d.l1_noise = d.kl = std::numeric_limits<double>::quiet_NaN();
    return d;
  }
  const double h = 2 * x_max / hist_bins;
  const auto add = [&](double count, double p) {
    const double f = count / n;
    d.l1 += std::abs(f - p);
    d.l1_noise += std::sqrt(2 * p * (1 - p) / (std::numbers::pi * n));
    if (f > 0 && p > 0) d.kl += f * std::log(f / p);
  };
  const double tail = gaussian_bin_probability(x_max, std::numeric_limits<double>::infinity());
  add(underflow, tail);
  add(overflow, tail);
  for (int k = 0; k < hist_bins; ++k)
    add(counts[k], gaussian_bin_probability(-x_max + k * h, -x_max + (k + 1) * h));
  return d;
}

}  // namespace gpf

namespace gpf {

std::vector<int> widening_bins(int hist_bins, double x_max, double fine_until, double growth) {
  const double h = 2 * x_max / hist_bins;
  // The positive half from its first edge at or above 0 (an odd count has a centre bin).
  const int start = (hist_bins + 1) / 2;
  std::vector<int> steps;
  double width = 1;
  for (int k = start; k < hist_bins;) {
    int step = 1;
    if ((k - start) * h + (hist_bins % 2 ? h / 2 : 0) >= fine_until - 1e-9 * h) {
      width *= growth;
      step = std::max(1, int(std::lround(width)));
    }
    int next = std::min(hist_bins, k + step);
    if (hist_bins - next > 0 && 2 * (hist_bins - next) < step) next = hist_bins;
    steps.push_back(next - k);
    k = next;
  }
  std::vector<int> edges;
  int k = hist_bins - start;  // the mirror of the positive half's first edge
  for (auto it = steps.rbegin(); it != steps.rend(); ++it) k -= *it;
  edges.push_back(k);
  for (auto it = steps.rbegin(); it != steps.rend(); ++it) edges.push_back(k += *it);
  if (hist_bins % 2) edges.push_back(k += 1);  // the centre bin
  for (int s : steps) edges.push_back(k += s);
  return edges;
}

}  // namespace gpf
