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
// The power law's s = alpha - 1 is sought in this range, wide enough for any tail of u / sigma.
constexpr double kSLo = 1e-4, kSHi = 99;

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

// One side's bins, the last one open (hi = infinity, the overflow). Bins after the last count
// are merged into the open one: empty bins add nothing to any likelihood, and the open bin's
// probability is the sum of theirs, so every fit is unchanged and cheaper. above[i] and
// filled[i]: counts and bins with counts at and above bin i.
struct Side {
  std::vector<double> lo, hi, count, log_lo, log_hi, above, filled;
};

Side make_side(std::span<const double> edges, std::span<const double> counts, double overflow) {
  std::size_t end = counts.size();  // bins [0, end) kept, the open one from edges[end]
  if (!(overflow > 0))
    while (end > 0 && !(counts[end - 1] > 0)) --end;
  Side s;
  for (std::size_t i = 0; i < end; ++i) {
    s.lo.push_back(edges[i]);
    s.hi.push_back(edges[i + 1]);
    s.count.push_back(counts[i]);
  }
  s.lo.push_back(edges[end]);
  s.hi.push_back(kInf);
  s.count.push_back(end == counts.size() ? overflow : 0.0);
  const std::size_t n = s.lo.size();
  s.log_lo.resize(n);
  s.log_hi.resize(n);
  s.above.assign(n + 1, 0.0);
  s.filled.assign(n + 1, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    s.log_lo[i] = s.lo[i] > 0 ? std::log(s.lo[i]) : -kInf;
    s.log_hi[i] = s.hi[i] == kInf ? kInf : s.hi[i] > 0 ? std::log(s.hi[i]) : -kInf;
  }
  for (std::size_t i = n; i-- > 0;) {
    s.above[i] = s.above[i + 1] + s.count[i];
    s.filled[i] = s.filled[i + 1] + (s.count[i] > 0 ? 1 : 0);
  }
  return s;
}

// d/ds and d^2/ds^2 of the power law's log-likelihood above bin f, s = alpha - 1. With
// S = exp(-s t), t = ln(edge / u_min), a bin's probability is S_lo - S_hi; each term
// ln(S_lo - S_hi) is concave in s, so the likelihood has one maximum.
void power_derivatives(const Side& side, std::size_t f, double s, double& d1, double& d2) {
  d1 = d2 = 0;
  const double base = side.log_lo[f];
  // S at each edge once: a bin's upper edge is the next one's lower edge.
  double tl = 0, sl = 1;
  for (std::size_t i = f; i < side.count.size(); ++i) {
    const double c = side.count[i];
    if (side.hi[i] == kInf) {  // ln S_lo = -s tl: linear in s
      d1 -= c * tl;
      break;
    }
    const double th = side.log_hi[i] - base, sh = std::exp(-s * th);
    if (c > 0) {
      const double p = sl - sh;  // relative rounding ~1e-16 / (s (th - tl)): harmless
      const double a = (th * sh - tl * sl) / p;
      d1 += c * a;
      d2 += c * ((tl * tl * sl - th * th * sh) / p - a * a);
    }
    tl = th, sl = sh;
  }
}

// The power law's maximum-likelihood s above bin f: Newton steps from s0, kept inside a bracket
// of the derivative's sign change (bisection when a step leaves it). info: -d^2 ln L / ds^2.
double solve_power(const Side& side, std::size_t f, double s0, double& info) {
  double a = kSLo, b = kSHi, s = std::clamp(s0, a, b), d1 = 0, d2 = 0;
  // Quadratic convergence from a warm start: 3-4 steps reach the 1e-9 relative tolerance, far
  // below any statistical error of alpha. info is taken at the last point evaluated, within
  // that tolerance of the optimum.
  for (int it = 0; it < 100; ++it) {
    power_derivatives(side, f, s, d1, d2);
    if (d1 > 0)
      a = s;
    else
      b = s;
    double next = d2 < 0 ? s - d1 / d2 : kNaN;
    if (!(next > a && next < b)) next = 0.5 * (a + b);
    const bool done = std::abs(next - s) <= 1e-9 * s || b - a <= 1e-12 * s;
    s = next;
    if (done) break;
  }
  info = -d2;
  return s;
}

// Kolmogorov-Smirnov distance of the power law 1 + s above bin f, over the lower edges.
double power_ks(const Side& side, std::size_t f, double s) {
  const double n = side.above[f], base = side.log_lo[f];
  double worst = 0;
  for (std::size_t i = f; i < side.count.size(); ++i)
    worst = std::max(worst, std::abs(side.above[i] / n - std::exp(-s * (side.log_lo[i] - base))));
  return worst;
}

struct PowerFit {
  bool ok = false;
  std::size_t first = 0;
  double alpha = kNaN, ks = kNaN, info = kNaN;
};

// The u_min (a lower edge in [u_min_lo, u_min_hi]) with the smallest KS distance among those
// that leave enough counts. Each candidate's Newton search starts from the previous optimum.
PowerFit select_power_law(const Side& side, const TailMleOptions& o, double s0) {
  PowerFit best;
  const double tol = 1e-9 * std::max(1.0, std::abs(o.u_min_hi));
  for (std::size_t f = 0; f + 1 < side.count.size(); ++f) {
    const double u = side.lo[f];
    if (!(u > 0) || u < o.u_min_lo - tol) continue;
    if (u > o.u_min_hi + tol) break;
    if (side.above[f] < o.min_tail_count || side.filled[f] < o.min_tail_bins)
      break;  // later u_min: fewer still
    double info = 0;
    const double s = solve_power(side, f, s0, info);
    s0 = s;
    const double ks = power_ks(side, f, s);
    if (!best.ok || ks < best.ks) best = PowerFit{true, f, 1 + s, ks, info};
  }
  return best;
}

// The bins from bin f on, for the alternatives and the likelihood ratios.
struct Tail {
  std::vector<double> lo, hi, count;
  double n = 0;
};

Tail tail_from(const Side& side, std::size_t f) {
  Tail t;
  t.lo.assign(side.lo.begin() + long(f), side.lo.end());
  t.hi.assign(side.hi.begin() + long(f), side.hi.end());
  t.count.assign(side.count.begin() + long(f), side.count.end());
  t.n = side.above[f];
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

// The alternatives' parameter that maximises the likelihood: golden-section search in ln p
// (the likelihood of each model is unimodal in its parameter). Once per tail, so not tuned.
double fit_parameter(TailModel model, const Tail& t) {
  const double lo = std::log(1e-4), hi = std::log(1e3);
  const double golden = (std::sqrt(5.0) - 1) / 2;
  double a = lo, b = hi;
  double c = b - golden * (b - a), d = a + golden * (b - a);
  double fc = log_likelihood(model, std::exp(c), t), fd = log_likelihood(model, std::exp(d), t);
  for (int k = 0; k < 100 && b - a > 1e-7; ++k) {
    if (fc >= fd) {
      b = d, d = c, fd = fc;
      c = b - golden * (b - a);
      fc = log_likelihood(model, std::exp(c), t);
    } else {
      a = c, c = d, fc = fd;
      d = a + golden * (b - a);
      fd = log_likelihood(model, std::exp(d), t);
    }
  }
  return std::exp(0.5 * (a + b));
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

PowerLawAt fit_power_law_at(std::span<const double> edges, std::span<const double> counts,
                            double overflow, double u_min, double min_count) {
  PowerLawAt r{kNaN, kNaN, kNaN, 0};
  if (counts.empty() || edges.size() != counts.size() + 1) return r;
  std::size_t k = 0;  // the edge nearest u_min (the last edge opens the overflow)
  for (std::size_t i = 1; i < edges.size(); ++i)
    if (std::abs(edges[i] - u_min) < std::abs(edges[k] - u_min)) k = i;
  r.u_min = edges[k];
  double n = overflow, filled = overflow > 0 ? 1 : 0;
  for (std::size_t i = k; i < counts.size(); ++i) {
    n += counts[i];
    filled += counts[i] > 0 ? 1 : 0;
  }
  r.tail_count = n;
  if (!(edges[k] > 0) || n < min_count || filled < 2 || !(n > 0)) return r;
  const Side side = make_side(edges, counts, overflow);
  // filled >= 2: a count lies above edge k, so the trimmed side still has it as a lower edge.
  const std::size_t f =
      std::size_t(std::find(side.lo.begin(), side.lo.end(), edges[k]) - side.lo.begin());
  double info = 0;
  const double s = solve_power(side, f, 4, info);
  r.alpha = 1 + s;
  r.alpha_err = info > 0 ? 1 / std::sqrt(info) : kNaN;
  return r;
}

TailMleFit fit_tail_mle(std::span<const double> edges, std::span<const double> counts,
                        double overflow, const TailMleOptions& options) {
  TailMleFit fit;
  fit.u_min = fit.tail_count = fit.alpha = fit.alpha_err = fit.alpha_err_fisher = fit.ks =
      fit.lambda = fit.b = kNaN;
  fit.lr_exponential = fit.p_exponential = fit.lr_stretched = fit.p_stretched = kNaN;
  if (counts.empty() || edges.size() != counts.size() + 1) return fit;
  // Only the bins from the lowest candidate u_min on enter any fit.
  std::size_t first = 0;
  while (first < counts.size() &&
         !(edges[first] > 0 && edges[first] >= options.u_min_lo * (1 - 1e-9)))
    ++first;
  if (first == counts.size()) return fit;
  const std::span<const double> tail_edges = edges.subspan(first),
                                tail_counts = counts.subspan(first);
  const Side side = make_side(tail_edges, tail_counts, overflow);
  const PowerFit best = select_power_law(side, options, 4);
  if (!best.ok) return fit;
  const Tail t = tail_from(side, best.first);
  fit.ok = true;
  fit.u_min = side.lo[best.first];
  fit.tail_count = t.n;
  fit.alpha = best.alpha;
  fit.alpha_err_fisher = best.info > 0 ? 1 / std::sqrt(best.info) : kNaN;
  fit.ks = best.ks;
  fit.lambda = fit_parameter(TailModel::exponential, t);
  fit.b = fit_parameter(TailModel::stretched_exponential, t);
  vuong(t, fit.alpha, TailModel::exponential, fit.lambda, fit.lr_exponential, fit.p_exponential);
  vuong(t, fit.alpha, TailModel::stretched_exponential, fit.b, fit.lr_stretched, fit.p_stretched);

  // Bootstrap: resample all counts of the side multinomially and redo the whole fit, u_min
  // included. Only the bins from the lowest candidate on matter, so the resample draws their
  // total (a binomial of all counts) and then spreads it over them as bin-wise binomials.
  if (options.bootstrap > 1 && t.n >= options.bootstrap_min_count) {
    std::mt19937_64 rng(options.seed);
    std::vector<double> all(tail_counts.begin(), tail_counts.end());
    all.push_back(overflow);
    double total = 0, above = 0;
    for (double c : counts) total += c;
    total += overflow;
    for (double c : all) above += c;
    std::vector<double> resampled(all.size());
    double sum = 0, sum2 = 0;
    int n = 0;
    for (int r = 0; r < options.bootstrap; ++r) {
      double left = double(std::binomial_distribution<std::uint64_t>(
                 std::uint64_t(total), std::clamp(above / total, 0.0, 1.0))(rng)),
             mass = 1;
      for (std::size_t i = 0; i < all.size(); ++i) {
        // The last bin takes what is left, whatever the rounding of mass.
        const double q = i + 1 == all.size() ? 1.0
                         : mass > 0          ? std::clamp(all[i] / above / mass, 0.0, 1.0)
                                             : 0.0;
        const auto k = left > 0 && all[i] > 0
                           ? std::binomial_distribution<std::uint64_t>(std::uint64_t(left), q)(rng)
                           : 0;
        resampled[i] = double(k);
        left -= double(k);
        mass -= all[i] / above;
      }
      const Side rs =
          make_side(tail_edges, std::span<const double>(resampled.data(), tail_counts.size()),
                    resampled.back());
      const PowerFit f = select_power_law(rs, options, fit.alpha - 1);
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
