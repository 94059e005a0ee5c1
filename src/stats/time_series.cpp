#include "stats/time_series.hpp"

#include <algorithm>
#include <cmath>
#include <istream>
#include <limits>
#include <ostream>

#include "engine/archive.hpp"
#include "stats/channel_statistics.hpp"

namespace gpf {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr char kMagic[9] = "GPFTSER1";
constexpr std::uint64_t kVersion = 2;

double mean_of(const std::vector<double>& v, std::size_t from, std::size_t to) {
  double s = 0;
  for (std::size_t k = from; k < to; ++k) s += v[k];
  return s / double(to - from);
}

// Student-t critical value with `dof` degrees of freedom at the two-sided level of z standard
// normal sigmas (Cornish-Fisher expansion, within 1 % for dof >= 5 and z <= 4): the block
// scatter is itself estimated from a few blocks, which widens the band (z = 3 at 8 dof: 4.3).
double student_critical(double z, double dof) {
  const double z2 = z * z, z3 = z2 * z, z5 = z3 * z2, z7 = z5 * z2;
  return z + (z3 + z) / (4 * dof) + (5 * z5 + 16 * z3 + 3 * z) / (96 * dof * dof) +
         (3 * z7 + 19 * z5 + 17 * z3 - 15 * z) / (384 * dof * dof * dof);
}

}  // namespace

TimeSeries::TimeSeries(const EngineConfig& engine, bool pattern)
    : engine_(engine), pattern_(pattern) {}

double TimeSeries::structure_max_of(const std::vector<double>& x, double length) {
  const std::size_t n = x.size();
  if (n == 0 || !(length > 0)) return kNaN;
  const int modes = std::min(kPatternModes, int(std::floor(length / 5)));
  double best = kNaN;
  // exp(-i k_n x) by the powers of exp(-i k_1 x): one sincos per disk for all modes.
  std::vector<double> re(modes, 0), im(modes, 0);
  const double k1 = 2 * M_PI / length;
  for (std::size_t j = 0; j < n; ++j) {
    const double c1 = std::cos(k1 * x[j]), s1 = -std::sin(k1 * x[j]);
    double c = c1, s = s1;
    for (int m = 0; m < modes; ++m) {
      re[m] += c, im[m] += s;
      const double cn = c * c1 - s * s1;
      s = c * s1 + s * c1, c = cn;
    }
  }
  for (int m = 0; m < modes; ++m) {
    const double S = (re[m] * re[m] + im[m] * im[m]) / double(n);
    best = std::isnan(best) ? S : std::max(best, S);
  }
  return best;
}

void TimeSeries::sample(const Snapshot& s, const Counters& counters) {
  const std::size_t n = s.vx.size();
  double mx = 0, my = 0, e = 0;
  for (std::size_t i = 0; i < n; ++i) {
    mx += s.vx[i];
    my += s.vy[i];
    e += 0.5 * (s.vx[i] * s.vx[i] + s.vy[i] * s.vy[i]);
  }
  const double dn = n > 0 ? double(n) : kNaN;
  mx /= dn;
  my /= dn;
  // Temperature about the instantaneous whole-channel mean velocity (as in RunSummary):
  // E / N = T + |V|^2 / 2 per disk.
  const double t = e / dn - 0.5 * (mx * mx + my * my);
  const std::uint64_t all = counters.collisions();
  const std::uint64_t d_all = all - std::min(all, last_collisions_);
  const std::uint64_t d_tc = counters.tc_elastic - std::min(counters.tc_elastic, last_tc_);
  time_.push_back(s.time);
  energy_.push_back(e);
  temperature_.push_back(t);
  flow_.push_back(mx);
  cpp_.push_back((2.0 * double(counters.pair_collisions) + double(counters.wall_collisions)) / dn);
  tc_fraction_.push_back(d_all > 0 ? double(d_tc) / double(d_all) : kNaN);
  if (pattern_) structure_.push_back(structure_max_of(s.x, s.length));
  last_collisions_ = all;
  last_tc_ = counters.tc_elastic;
}

std::vector<Observable> TimeSeries::results() const {
  const UnitNames u = unit_names(engine_.gravity > 0);
  const std::vector<std::size_t> shape{time_.size()};
  std::vector<Observable> out = {
      {"time_series/time", shape, time_, u.time, "time of each sample"},
      {"time_series/kinetic_energy", shape, energy_, u.energy, "total kinetic energy, lab frame"},
      {"time_series/temperature", shape, temperature_, u.temperature,
       "per degree of freedom, about the instantaneous whole-channel mean velocity"},
      {"time_series/flow_rate", shape, flow_, u.velocity, "Q(t), mean c_x of all disks"},
      {"time_series/collisions_per_particle", shape, cpp_, "1",
       "cumulative (2 pair + wall collisions) / N"},
      {"time_series/tc_fraction", shape, tc_fraction_, "1",
       "fraction of the collisions since the previous sample made elastic by the TC rule"},
  };
  if (pattern_)
    out.push_back({"time_series/structure_max", shape, structure_, "1",
                   "largest S(k) of the disks' x along the channel over the 16 longest "
                   "wavelengths (at least 5 d): 1 for independent disks, large for slugs"});
  return out;
}

std::optional<double> TimeSeries::steady_since(double window_cpp, double z, int blocks) const {
  const auto q = steady_since_series(time_, cpp_, flow_, window_cpp, z, blocks);
  const auto e = steady_since_series(time_, cpp_, energy_, window_cpp, z, blocks);
  if (!q || !e) return std::nullopt;
  if (!pattern_) return std::max(*q, *e);
  const auto p = steady_since_series(time_, cpp_, structure_, window_cpp, z, blocks);
  if (!p) return std::nullopt;
  return std::max({*q, *e, *p});
}

std::optional<double> steady_since_series(const std::vector<double>& time,
                                          const std::vector<double>& clock,
                                          const std::vector<double>& value, double window, double z,
                                          int blocks) {
  const std::size_t n = std::min({time.size(), clock.size(), value.size()});
  if (n == 0 || blocks < 3 || clock[n - 1] - clock[0] < window) return std::nullopt;
  // Samples of the last window.
  std::size_t first = n - 1;
  while (first > 0 && clock[n - 1] - clock[first - 1] <= window) --first;
  const std::size_t len = (n - first) / std::size_t(blocks);
  if (len < 1) return std::nullopt;
  const std::size_t w0 = n - len * blocks;
  std::vector<double> m(blocks);
  for (int b = 0; b < blocks; ++b) m[b] = mean_of(value, w0 + b * len, w0 + (b + 1) * len);
  // 1. No trend across the window: t-test of the slope of the block means.
  const double kb = (blocks - 1) / 2.0;
  double mean = 0, sxx = 0, sxy = 0;
  for (int b = 0; b < blocks; ++b) mean += m[b];
  mean /= blocks;
  for (int b = 0; b < blocks; ++b) {
    sxx += (b - kb) * (b - kb);
    sxy += (b - kb) * (m[b] - mean);
  }
  const double slope = sxy / sxx;
  double res = 0, scatter = 0;
  for (int b = 0; b < blocks; ++b) {
    const double r = m[b] - mean - slope * (b - kb);
    res += r * r;
    scatter += (m[b] - mean) * (m[b] - mean);
  }
  const double slope_err = std::sqrt(res / (blocks - 2) / sxx);
  if (std::abs(slope) > student_critical(z, blocks - 2) * slope_err) return std::nullopt;
  // 2. Extend backwards while earlier blocks agree with the window's mean.
  const double sigma_b = std::sqrt(scatter / (blocks - 1));
  const double tol = student_critical(z, blocks - 1) * sigma_b * std::sqrt(1 + 1.0 / blocks);
  std::size_t start = w0;
  int failures = 0;
  for (std::size_t end = w0; end >= len; end -= len) {
    const double mb = mean_of(value, end - len, end);
    if (std::abs(mb - mean) <= tol) {
      start = end - len;
      failures = 0;
    } else if (++failures == 2) {
      break;
    }
  }
  return time[start];
}

void TimeSeries::save(std::ostream& out) const {
  ArchiveWriter w(out);
  w.tag(kMagic);
  w.put(std::uint64_t(kVersion));
  for (const auto* v : {&time_, &energy_, &temperature_, &flow_, &cpp_, &tc_fraction_, &structure_})
    w.put(*v);
  w.put(std::uint64_t(last_collisions_));
  w.put(std::uint64_t(last_tc_));
}

void TimeSeries::load(std::istream& in) {
  ArchiveReader r(in);
  r.expect(kMagic);
  if (r.value<std::uint64_t>() != kVersion)
    throw std::runtime_error("checkpoint: statistics written by another version of gpf");
  for (auto* v : {&time_, &energy_, &temperature_, &flow_, &cpp_, &tc_fraction_, &structure_})
    *v = r.value<std::vector<double>>();
  last_collisions_ = r.value<std::uint64_t>();
  last_tc_ = r.value<std::uint64_t>();
}

}  // namespace gpf
