#include "stats/tail_mle.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace gpf {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// P(u >= x | u >= u_min).
double survival(TailModel model, double p, double u_min, double x) {
  if (x == kInf) return 0;
  switch (model) {
    case TailModel::power_law:
      return std::pow(x / u_min, 1 - p);
    case TailModel::exponential:
      return std::exp(-p * (x - u_min));
    case TailModel::stretched_exponential:
      return std::exp(-p * (std::pow(x, 1.5) - std::pow(u_min, 1.5)));
  }
  return kNaN;
}

// The bins from u_min on: lower edges, upper edges (infinity for the overflow) and counts.
struct Tail {
  std::vector<double> lo, hi, count;
  double n = 0;
};

Tail tail_from(std::span<const double> edges, std::span<const double> counts, double overflow,
               std::size_t first) {
  Tail t;
  for (std::size_t i = first; i < counts.size(); ++i) {
    t.lo.push_back(edges[i]);
    t.hi.push_back(edges[i + 1]);
    t.count.push_back(counts[i]);
    t.n += counts[i];
  }
  t.lo.push_back(edges[counts.size()]);
  t.hi.push_back(kInf);
  t.count.push_back(overflow);
  t.n += overflow;
  return t;
}

double log_likelihood(TailModel model, double p, const Tail& t) {
  const double u_min = t.lo.front();
  double sum = 0;
  for (std::size_t i = 0; i < t.count.size(); ++i) {
    if (t.count[i] == 0) continue;
    const double prob = tail_bin_probability(model, p, u_min, t.lo[i], t.hi[i]);
    if (!(prob > 0)) return -kInf;
    sum += t.count[i] * std::log(prob);
  }
  return sum;
}

// The parameter that maximises the likelihood: golden-section search in ln p over a range wide
// enough for any tail of u / sigma (the likelihood of each model is unimodal in its parameter).
double fit_parameter(TailModel model, const Tail& t) {
  const double lo = model == TailModel::power_law ? std::log(1.0001 - 1) : std::log(1e-4);
  const double hi = std::log(model == TailModel::power_law ? 100.0 : 1e3);
  // Power law: the search variable is ln(alpha - 1), so that alpha stays above 1.
  const auto param = [&](double s) {
    return model == TailModel::power_law ? 1 + std::exp(s) : std::exp(s);
  };
  const double golden = (std::sqrt(5.0) - 1) / 2;
  double a = lo, b = hi;
  double c = b - golden * (b - a), d = a + golden * (b - a);
  double fc = log_likelihood(model, param(c), t), fd = log_likelihood(model, param(d), t);
  for (int k = 0; k < 100 && b - a > 1e-7; ++k) {
    if (fc >= fd) {
      b = d, d = c, fd = fc;
      c = b - golden * (b - a);
      fc = log_likelihood(model, param(c), t);
    } else {
      a = c, c = d, fc = fd;
      d = a + golden * (b - a);
      fd = log_likelihood(model, param(d), t);
    }
  }
  return param(0.5 * (a + b));
}

double ks_distance(TailModel model, double p, const Tail& t) {
  const double u_min = t.lo.front();
  double above = t.n, worst = 0;
  for (std::size_t i = 0; i < t.count.size(); ++i) {
    worst = std::max(worst, std::abs(above / t.n - survival(model, p, u_min, t.lo[i])));
    above -= t.count[i];
  }
  return worst;
}

struct PowerFit {
  bool ok = false;
  std::size_t first = 0;
  double alpha = kNaN, ks = kNaN;
};

// The u_min (an edge) with the smallest KS distance among those that leave enough counts.
PowerFit select_power_law(std::span<const double> edges, std::span<const double> counts,
                          double overflow, const TailMleOptions& o) {
  PowerFit best;
  for (std::size_t first = 0; first < counts.size(); ++first) {
    if (!(edges[first] > 0)) continue;
    const Tail t = tail_from(edges, counts, overflow, first);
    const auto filled =
        std::count_if(t.count.begin(), t.count.end(), [](double c) { return c > 0; });
    if (t.n < o.min_tail_count || filled < o.min_tail_bins) break;  // later u_min: fewer still
    const double alpha = fit_parameter(TailModel::power_law, t);
    const double ks = ks_distance(TailModel::power_law, alpha, t);
    if (!best.ok || ks < best.ks) best = PowerFit{true, first, alpha, ks};
  }
  return best;
}

// Vuong's test: the summed log-likelihood ratio of the power law over the alternative, each
// count one observation, and the two-sided p-value of its sign.
void vuong(const Tail& t, double alpha, TailModel alternative, double p_alt, double& ratio,
           double& p_value) {
  const double u_min = t.lo.front();
  std::vector<double> l(t.count.size(), 0.0);
  double sum = 0;
  for (std::size_t i = 0; i < t.count.size(); ++i) {
    if (t.count[i] == 0) continue;
    l[i] = std::log(tail_bin_probability(TailModel::power_law, alpha, u_min, t.lo[i], t.hi[i])) -
           std::log(tail_bin_probability(alternative, p_alt, u_min, t.lo[i], t.hi[i]));
    sum += t.count[i] * l[i];
  }
  const double mean = sum / t.n;
  double var = 0;
  for (std::size_t i = 0; i < t.count.size(); ++i)
    if (t.count[i] > 0) var += t.count[i] * (l[i] - mean) * (l[i] - mean);
  var /= t.n;
  ratio = sum;
  p_value = var > 0 ? std::erfc(std::abs(sum) / std::sqrt(2 * t.n * var)) : 1.0;
}

}  // namespace

double tail_bin_probability(TailModel model, double p, double u_min, double lo, double hi) {
  return survival(model, p, u_min, lo) - survival(model, p, u_min, hi);
}

TailMleFit fit_tail_mle(std::span<const double> edges, std::span<const double> counts,
                        double overflow, const TailMleOptions& options) {
  TailMleFit fit;
  fit.u_min = fit.tail_count = fit.alpha = fit.alpha_err = fit.ks = fit.lambda = fit.b = kNaN;
  fit.lr_exponential = fit.p_exponential = fit.lr_stretched = fit.p_stretched = kNaN;
  if (counts.empty() || edges.size() != counts.size() + 1) return fit;
  const PowerFit best = select_power_law(edges, counts, overflow, options);
  if (!best.ok) return fit;
  const Tail t = tail_from(edges, counts, overflow, best.first);
  fit.ok = true;
  fit.u_min = edges[best.first];
  fit.tail_count = t.n;
  fit.alpha = best.alpha;
  fit.ks = best.ks;
  fit.lambda = fit_parameter(TailModel::exponential, t);
  fit.b = fit_parameter(TailModel::stretched_exponential, t);
  vuong(t, fit.alpha, TailModel::exponential, fit.lambda, fit.lr_exponential, fit.p_exponential);
  vuong(t, fit.alpha, TailModel::stretched_exponential, fit.b, fit.lr_stretched, fit.p_stretched);

  // Bootstrap: resample all counts of the side (multinomially, as bin-wise binomials) and redo
  // the whole fit, u_min included.
  if (options.bootstrap > 1) {
    std::mt19937_64 rng(options.seed);
    std::vector<double> all(counts.begin(), counts.end());
    all.push_back(overflow);
    double total = 0;
    for (double c : all) total += c;
    std::vector<double> resampled(all.size());
    double sum = 0, sum2 = 0;
    int n = 0;
    for (int r = 0; r < options.bootstrap; ++r) {
      double left = total, mass = 1;
      for (std::size_t i = 0; i < all.size(); ++i) {
        const double q = mass > 0 ? std::clamp(all[i] / total / mass, 0.0, 1.0) : 0.0;
        const auto k =
            left > 0 ? std::binomial_distribution<std::uint64_t>(std::uint64_t(left), q)(rng) : 0;
        resampled[i] = double(k);
        left -= double(k);
        mass -= all[i] / total;
      }
      const PowerFit f =
          select_power_law(edges, std::span<const double>(resampled.data(), counts.size()),
                           resampled.back(), options);
      if (!f.ok) continue;
      sum += f.alpha;
      sum2 += f.alpha * f.alpha;
      ++n;
    }
    if (n > 1) fit.alpha_err = std::sqrt(std::max(0.0, (sum2 - sum * sum / n) / (n - 1)));
  }
  return fit;
}

}  // namespace gpf
