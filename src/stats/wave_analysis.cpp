#include "stats/wave_analysis.hpp"

#include "common/units.hpp"

#include <fftw3.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstddef>
#include <limits>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace gpf {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = std::numbers::pi;
constexpr double kDiskArea = kPi / 4;
constexpr double kRadius = 0.5;

// The FFTW planner is not thread-safe; execution of a finished plan is.
std::mutex& planner_mutex() {
  static std::mutex m;
  return m;
}

template <class T>
struct FftwArray {
  T* p = nullptr;
  explicit FftwArray(std::size_t n) : p(static_cast<T*>(fftw_malloc(sizeof(T) * n))) {
    if (!p) throw std::bad_alloc();
  }
  ~FftwArray() { fftw_free(p); }
  FftwArray(const FftwArray&) = delete;
  FftwArray& operator=(const FftwArray&) = delete;
};

struct Plan {
  fftw_plan p = nullptr;
  explicit Plan(fftw_plan plan) : p(plan) {
    if (!p) throw std::runtime_error("analyse_waves: FFTW could not make a plan");
  }
  ~Plan() {
    std::lock_guard lock(planner_mutex());
    fftw_destroy_plan(p);
  }
  Plan(const Plan&) = delete;
  Plan& operator=(const Plan&) = delete;
};

template <class... A>
[[noreturn]] void fail(const A&... parts) {
  std::ostringstream s;
  s << "analyse_waves: ";
  (s << ... << parts);
  throw std::invalid_argument(s.str());
}

void validate(const WaveFieldView& f, const WaveAnalysisOptions& o) {
  if (o.blocks < 2) fail("blocks = ", o.blocks, " must be >= 2 (errors are spreads over blocks)");
  if (f.columns < 8) fail("columns = ", f.columns, " must be >= 8");
  if (f.rows < 8 * o.blocks)
    fail("rows = ", f.rows, " must be >= 8 * blocks = ", 8 * o.blocks,
         " (at least 8 rows in each of ", o.blocks, " blocks)");
  if (!std::isfinite(f.dt) || f.dt <= 0) fail("dt = ", f.dt, " must be finite and > 0");
  if (!std::isfinite(f.dx) || f.dx <= 0) fail("dx = ", f.dx, " must be finite and > 0");
  if (!std::isfinite(f.band_height) || f.band_height <= 0)
    fail("band_height = ", f.band_height, " must be finite and > 0");
  if (!std::isfinite(f.frame_velocity))
    fail("frame_velocity = ", f.frame_velocity, " must be finite");
  if (!std::isfinite(o.lambda_min) || o.lambda_min < 0)
    fail("lambda_min = ", o.lambda_min, " must be finite and >= 0");
  if (o.growth_windows < 3) fail("growth_windows = ", o.growth_windows, " must be >= 3");
  if (o.kinematic_window < 0 || o.kinematic_window > f.columns)
    fail("kinematic_window = ", o.kinematic_window, " must be in [0, columns = ", f.columns,
         "] (0 = automatic)");
  if (!f.nu) fail("nu is null: need rows * columns values");
  if (!f.j) fail("j is null: need rows * columns values");
  const std::size_t n = std::size_t(f.rows) * std::size_t(f.columns);
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(f.nu[i]))
      fail("nu[", i / f.columns, "][", i % f.columns, "] = ", f.nu[i], " must be finite");
    if (!std::isfinite(f.j[i]))
      fail("j[", i / f.columns, "][", i % f.columns, "] = ", f.j[i], " must be finite");
  }
}

// Fraction of a disk centred at 0 that lies at x < s (closed form of the circle segment).
double disk_fraction_below(double s) {
  const double t = std::clamp(s / kRadius, -1.0, 1.0);
  return 0.5 + (t * std::sqrt(1 - t * t) + std::asin(t)) / kPi;
}

// Gauss-Legendre rule on [0, 1] (Newton on P_n from the asymptotic guesses).
void gauss_legendre(int n, std::vector<double>& x, std::vector<double>& w) {
  x.resize(n);
  w.resize(n);
  const auto legendre = [n](double z) {
    double p0 = 1, p1 = z;
    for (int l = 2; l <= n; ++l) {
      const double p2 = ((2 * l - 1) * z * p1 - (l - 1) * p0) / l;
      p0 = p1;
      p1 = p2;
    }
    return std::pair{p1, n * (z * p1 - p0) / (z * z - 1)};  // P_n, P_n'
  };
  for (int i = 0; i < n; ++i) {
    double z = std::cos(kPi * (i + 0.75) / (n + 0.5));
    for (int it = 0; it < 100; ++it) {
      const auto [p, dp] = legendre(z);
      const double dz = p / dp;
      z -= dz;
      if (std::abs(dz) < 1e-15) break;
    }
    const double dp = legendre(z).second;
    x[i] = (1 - z) / 2;
    w[i] = 1 / ((1 - z * z) * dp * dp);  // 2 / ((1 - z^2) P_n'^2), halved for [0, 1]
  }
}

template <class V>
std::pair<double, double> mean_and_error(const V& v) {
  const double n = double(v.size());
  double mean = 0;
  for (double x : v) mean += x;
  mean /= n;
  double ss = 0;
  for (double x : v) ss += (x - mean) * (x - mean);
  return {mean, std::sqrt(ss / (n - 1) / n)};
}

std::string fmt_number(double x) {
  std::ostringstream s;
  s.precision(3);
  s << x;
  return s.str();
}

std::string fmt_share(const char* what, double share, const char* bound) {
  return "the share of " + std::string(what) + " is " + fmt_number(100 * share) + " %, " + bound;
}

}  // namespace

std::vector<double> structure_factor_noise(const std::vector<double>& k, double dx) {
  if (!std::isfinite(dx) || dx <= 0)
    throw std::invalid_argument("structure_factor_noise: dx must be finite and > 0");
  // The disk centre x runs over one column [0, dx) (a shift by dx only rotates every phase). The
  // weights w_j(x) = F((j+1) dx - x) - F(j dx - x) of the columns j are analytic in x except where
  // x +- 1/2 meets a column edge, i.e. at x = (1/2 mod dx) and dx - (1/2 mod dx); there they go
  // as sqrt(eps) * (analytic). Pieces between these points, each cut into panels mapped by
  // x = p + (q - p) s^2 (3 - 2 s) (eps ~ s^2), make the integrand analytic in s, so that
  // Gauss-Legendre converges geometrically.
  const double a = std::fmod(kRadius, dx);
  std::vector<double> cuts = {0, a, dx - a, dx};
  std::sort(cuts.begin(), cuts.end());
  constexpr int kPanels = 8, kOrder = 24;
  std::vector<double> gx, gw;
  gauss_legendre(kOrder, gx, gw);
  std::vector<double> nodes, weights;
  for (std::size_t c = 0; c + 1 < cuts.size(); ++c) {
    const double len = cuts[c + 1] - cuts[c];
    if (len <= 1e-14 * dx) continue;
    for (int p = 0; p < kPanels; ++p) {
      const double lo = cuts[c] + len * p / kPanels, h = len / kPanels;
      for (int i = 0; i < kOrder; ++i) {
        const double s = gx[i];
        nodes.push_back(lo + h * s * s * (3 - 2 * s));
        weights.push_back(gw[i] * h * 6 * s * (1 - s) / dx);  // mean over the column
      }
    }
  }
  // Columns a disk centred in [0, dx) can reach, with a margin of one each side.
  const int j_lo = int(std::floor(-kRadius / dx)) - 1;
  const int j_hi = int(std::floor((dx + kRadius) / dx)) + 1;
  const int nj = j_hi - j_lo + 1;
  Eigen::MatrixXd w(nodes.size(), nj);
  for (std::size_t i = 0; i < nodes.size(); ++i)
    for (int j = 0; j < nj; ++j) {
      const double edge = (j_lo + j) * dx - nodes[i];
      w(i, j) = disk_fraction_below(edge + dx) - disk_fraction_below(edge);
    }
  const Eigen::Map<const Eigen::VectorXd> q(weights.data(), Eigen::Index(weights.size()));
  // Unwrapped columns suffice: e^{-i k x} has period L, so a column past the end is its image.
  std::vector<double> s0(k.size());
  Eigen::VectorXd re(nj), im(nj);
  for (std::size_t n = 0; n < k.size(); ++n) {
    for (int j = 0; j < nj; ++j) {
      re(j) = std::cos(k[n] * (j_lo + j) * dx);
      im(j) = std::sin(k[n] * (j_lo + j) * dx);
    }
    const Eigen::VectorXd fr = w * re, fi = w * im;
    s0[n] = q.dot((fr.array().square() + fi.array().square()).matrix());
  }
  return s0;
}

namespace {

// The field and the shape of the analysis, shared by its stages.
struct Field {
  const WaveFieldView& f;
  const WaveAnalysisOptions& o;
  int M, B, T, nk, nc;
  std::size_t used;
  double count_per_nu;
  Field(const WaveFieldView& view, const WaveAnalysisOptions& options)
      : f(view),
        o(options),
        M(view.columns),
        B(options.blocks),
        T(view.rows / options.blocks),
        nk(view.columns / 2),
        nc(view.columns / 2 + 1),
        used(std::size_t(B) * std::size_t(T)),
        count_per_nu(view.dx * view.band_height / kDiskArea) {}
  double nu(std::size_t row, int m) const { return f.nu[row * M + m]; }
  double j(std::size_t row, int m) const { return f.j[row * M + m]; }
};

// Row-wise transforms of the count fluctuations along x, T rows at a time, and in place along t.
struct Transforms {
  const Field& F;
  FftwArray<double> in;
  FftwArray<fftw_complex> out;
  std::unique_ptr<Plan> along_x, along_t;
  explicit Transforms(const Field& field)
      : F(field), in(std::size_t(field.T) * field.M), out(std::size_t(field.T) * field.nc) {
    int M = F.M, T = F.T;
    std::lock_guard lock(planner_mutex());
    // Rows along x (r2c, e^{-i k x}), then columns along t with e^{+i omega t} (FFTW_BACKWARD)
    // in place; FFTW_ESTIMATE neither touches the arrays nor depends on timings.
    along_x = std::make_unique<Plan>(fftw_plan_many_dft_r2c(1, &M, T, in.p, nullptr, 1, M, out.p,
                                                            nullptr, 1, F.nc, FFTW_ESTIMATE));
    along_t =
        std::make_unique<Plan>(fftw_plan_many_dft(1, &T, F.nc, out.p, nullptr, F.nc, 1, out.p,
                                                  nullptr, F.nc, 1, FFTW_BACKWARD, FFTW_ESTIMATE));
  }
  // Block b's count fluctuations into `in`, and their transform along x into `out`.
  void block(int b) {
    for (int t = 0; t < F.T; ++t) {
      const std::size_t row = std::size_t(b) * F.T + t;
      double mean = 0;
      for (int m = 0; m < F.M; ++m) mean += F.nu(row, m);
      mean = mean * F.count_per_nu / F.M;
      for (int m = 0; m < F.M; ++m)
        in.p[std::size_t(t) * F.M + m] = F.nu(row, m) * F.count_per_nu - mean;
    }
    fftw_execute(along_x->p);
  }
  std::complex<double> at(int t, int n) const {  // a_{k_n}(t) of the last block, n = 1 .. nk
    const fftw_complex& z = out.p[std::size_t(t) * F.nc + n];
    return {z[0], z[1]};
  }
};

void mean_flow(const Field& F, WaveAnalysis& r) {
  std::vector<double> nu_b(F.B, 0.0), j_b(F.B, 0.0);
  for (int b = 0; b < F.B; ++b)
    for (std::size_t t = std::size_t(b) * F.T; t < std::size_t(b + 1) * F.T; ++t)
      for (int m = 0; m < F.M; ++m) nu_b[b] += F.nu(t, m), j_b[b] += F.j(t, m);
  double nu_sum = 0, j_sum = 0;
  for (int b = 0; b < F.B; ++b) nu_sum += nu_b[b], j_sum += j_b[b];
  r.mean_nu = nu_sum / (double(F.used) * F.M);
  r.mean_count = nu_sum * F.count_per_nu / double(F.used);
  std::vector<double> u_b(F.B);
  for (int b = 0; b < F.B; ++b) u_b[b] = nu_b[b] > 0 ? j_b[b] / nu_b[b] : kNaN;
  r.mean_flow = nu_sum > 0 ? j_sum / nu_sum : kNaN;
  r.mean_flow_err = mean_and_error(u_b).second;
}

// S(k), S_noise, the space-time power and S per growth window.
void spectrum(const Field& F, Transforms& X, WaveAnalysis& r) {
  const int T = F.T, nk = F.nk;
  r.k.resize(nk);
  for (int n = 1; n <= nk; ++n) r.k[n - 1] = 2 * kPi * n / r.length;
  r.S_noise = structure_factor_noise(r.k, F.f.dx);
  r.omega.resize(T);
  for (int i = 0; i < T; ++i) r.omega[i] = 2 * kPi * (i - T / 2) / (T * F.f.dt);
  std::vector<double> hann(T);
  double hann2 = 0;
  for (int t = 0; t < T; ++t) {
    hann[t] = 0.5 * (1 - std::cos(2 * kPi * t / T));
    hann2 += hann[t] * hann[t];
  }
  const int G = r.growth_windows, R = r.window_rows;
  r.S_window.assign(std::size_t(G) * nk, 0.0);
  std::vector<double> s_sum(nk, 0.0);
  r.power.assign(std::size_t(nk) * T, 0.0);
  for (int b = 0; b < F.B; ++b) {
    X.block(b);
    for (int t = 0; t < T; ++t) {
      const int w = (b * T + t) / R;
      for (int n = 1; n <= nk; ++n) {
        fftw_complex& z = X.out.p[std::size_t(t) * F.nc + n];
        const double p = z[0] * z[0] + z[1] * z[1];
        s_sum[n - 1] += p;
        if (w < G) r.S_window[std::size_t(w) * nk + n - 1] += p;
        z[0] *= hann[t];
        z[1] *= hann[t];
      }
    }
    fftw_execute(X.along_t->p);
    for (int n = 1; n <= nk; ++n)
      for (int i = 0; i < T; ++i) {
        const fftw_complex& z = X.out.p[std::size_t((i - T / 2 + T) % T) * F.nc + n];
        r.power[std::size_t(n - 1) * T + i] += z[0] * z[0] + z[1] * z[1];
      }
  }
  // Phases of x_m = (m + 1/2) dx instead of m dx change no modulus, so the FFTs are used as is.
  r.S.resize(nk);
  r.S_over_noise.resize(nk);
  for (int n = 0; n < nk; ++n) {
    r.S[n] = s_sum[n] / (double(F.used) * r.mean_count);
    r.S_over_noise[n] = r.S[n] / r.S_noise[n];
  }
  for (double& v : r.S_window) v /= R * r.mean_count;
  for (double& p : r.power) p /= F.B * T * hann2 * r.mean_count;
}

// Wavelengths L / n >= lambda_min; the relative slack keeps L / n == lambda_min in.
bool eligible(const WaveAnalysis& r, const WaveAnalysisOptions& o, int n) {
  return r.length / (n + 1) >= o.lambda_min * (1 - 1e-12);
}

void structure_maximum(const Field& F, WaveAnalysis& r) {
  r.S_max_over_noise = r.S_max_wavelength = kNaN;
  for (int n = 0; n < F.nk && eligible(r, F.o, n); ++n) {
    const double v = r.S_over_noise[n];
    if (std::isnan(v) || v <= r.S_max_over_noise)
      continue;  // v <= NaN is false: the first value is taken
    r.S_max_over_noise = v;
    r.S_max_wavelength = r.length / (n + 1);
  }
}

// R(tau) for tau = 1 .. T over the whole series: its minimum and where it occurs.
void coherence(const std::vector<std::complex<double>>& a, int T, WaveAnalysis& r) {
  r.coherence = kNaN;
  r.coherence_lag = 0;
  for (int tau = 1; tau <= T && std::size_t(tau) < a.size(); ++tau) {
    std::complex<double> sum = 0;
    double weight = 0;
    for (std::size_t t = 0; t + tau < a.size(); ++t) {
      sum += a[t + tau] * std::conj(a[t]);
      weight += std::abs(a[t + tau]) * std::abs(a[t]);
    }
    const double R = weight > 0 ? std::abs(sum) / weight : kNaN;
    if (!(R >= r.coherence)) r.coherence = R, r.coherence_lag = tau;  // NaN: the first is taken
  }
}

// The dominant mode: its power fraction, per-block phase speeds and its coherence.
void dominant_mode(const Field& F, Transforms& X, WaveAnalysis& r) {
  const int T = F.T;
  r.wavelength = r.phase_speed = r.phase_speed_err = r.omega_peak = r.power_fraction = kNaN;
  r.phase_step = kNaN;
  double best = 0;
  std::vector<double> total(F.nk, 0.0);
  for (int n = 0; n < F.nk; ++n)
    for (int i = 0; i < T; ++i) total[n] += r.power[std::size_t(n) * T + i];
  for (int n = 0; n < F.nk && eligible(r, F.o, n); ++n)
    if (total[n] > best) best = total[n], r.mode = n;
  if (r.mode < 0) {
    r.coherence = kNaN;
    return;
  }
  const int n = r.mode;
  const double k = r.k[n];
  r.wavelength = 2 * kPi / k;
  const double* p = &r.power[std::size_t(n) * T];
  const int peak = int(std::max_element(p, p + T) - p);
  r.power_fraction = (p[(peak + T - 1) % T] + p[peak] + p[(peak + 1) % T]) / total[n];
  r.omega_peak = r.omega[peak] + k * F.f.frame_velocity;
  // Phase slope per block: a line through the unwrapped phase, t centred on the block.
  Eigen::MatrixXd design(T, 2);
  for (int t = 0; t < T; ++t) design(t, 0) = 1, design(t, 1) = (t - 0.5 * (T - 1)) * F.f.dt;
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(design);
  Eigen::VectorXd phase(T);
  std::vector<double> c_b(F.B), omega_b(F.B);
  std::vector<std::complex<double>> series(F.used);
  for (int b = 0; b < F.B; ++b) {
    X.block(b);
    double prev = 0;
    for (int t = 0; t < T; ++t) {
      const std::complex<double> z = X.at(t, n + 1);
      series[std::size_t(b) * T + t] = z;
      const double raw = std::arg(z);
      phase(t) = t == 0 ? raw : phase(t - 1) + std::remainder(raw - prev, 2 * kPi);
      prev = raw;
    }
    omega_b[b] = -qr.solve(phase)(1);
    c_b[b] = omega_b[b] / k + F.f.frame_velocity;
  }
  std::tie(r.phase_speed, r.phase_speed_err) = mean_and_error(c_b);
  r.phase_step = std::abs(mean_and_error(omega_b).first) * F.f.dt;
  coherence(series, T, r);
}

void kinematic_speed(const Field& F, WaveAnalysis& r) {
  const int M = F.M, T = F.T;
  const int W = F.o.kinematic_window > 0 ? F.o.kinematic_window
                                         : std::clamp(int(std::lround(5 / F.f.dx)), 1, M);
  r.kinematic_window = W;
  const int windows = M / W;
  std::vector<double> nu_w(F.used * windows), j_w(F.used * windows);
  for (std::size_t t = 0; t < F.used; ++t)
    for (int w = 0; w < windows; ++w) {
      double sn = 0, sj = 0;
      for (int m = w * W; m < (w + 1) * W; ++m) sn += F.nu(t, m), sj += F.j(t, m);
      nu_w[t * windows + w] = sn / W;
      j_w[t * windows + w] = sj / W;
    }
  // The fit runs in z = (nu - nubar) / s, s the spread of the window values, so that the normal
  // equations stay well conditioned however small the fluctuations of nu are.
  double s2 = 0;
  for (double v : nu_w) s2 += (v - r.mean_nu) * (v - r.mean_nu);
  const double s = std::sqrt(s2 / double(nu_w.size()));
  const auto solve = [s](const Eigen::Matrix3d& g, const Eigen::Vector3d& rhs) {
    const Eigen::ColPivHouseholderQR<Eigen::Matrix3d> qr(g);
    if (!(s > 0) || qr.rank() < 3) return Eigen::Vector3d::Constant(kNaN).eval();
    const Eigen::Vector3d c = qr.solve(rhs);
    return Eigen::Vector3d(c(0), c(1) / s, c(2) / (s * s));
  };
  Eigen::Matrix3d g_all = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs_all = Eigen::Vector3d::Zero();
  std::vector<double> b_b(F.B);
  for (int b = 0; b < F.B; ++b) {
    Eigen::Matrix3d g = Eigen::Matrix3d::Zero();
    Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
    for (std::size_t i = std::size_t(b) * T * windows; i < std::size_t(b + 1) * T * windows; ++i) {
      const double z = s > 0 ? (nu_w[i] - r.mean_nu) / s : 0;
      const Eigen::Vector3d x(1, z, z * z);
      g += x * x.transpose();
      rhs += x * j_w[i];
    }
    b_b[b] = solve(g, rhs)(1);
    g_all += g;
    rhs_all += rhs;
  }
  const Eigen::Vector3d c = solve(g_all, rhs_all);
  r.flux_fit = {c(0), c(1), c(2)};
  r.kinematic_speed = c(1);
  r.kinematic_speed_err = mean_and_error(b_b).second;
}

// The histogram of nu and the slug verdict.
void slug_verdict(const Field& F, WaveAnalysis& r) {
  std::array<double, kHistogramBins> h{};
  std::size_t dense = 0;
  for (std::size_t t = 0; t < F.used; ++t)
    for (int m = 0; m < F.M; ++m) {
      const double v = F.nu(t, m);
      dense += v >= kDenseNu;
      h[std::clamp(int(std::floor(v / kHistogramBin)), 0, kHistogramBins - 1)] += 1;
    }
  const double cells = double(F.used) * F.M;
  for (double& v : h) v /= cells;
  r.nu_histogram = h;
  r.dense_share = double(dense) / cells;
  if (r.dense_share < kDenseShare) {
    r.slugs_reason = fmt_share("cells with nu >= 0.6", r.dense_share, "below 5 %");
    return;
  }
  const int split = int(std::lround(kDenseNu / kHistogramBin));
  const int gas = int(std::max_element(h.begin(), h.begin() + split) - h.begin());
  const int slug = int(std::max_element(h.begin() + split, h.end()) - h.begin());
  const double dip = *std::min_element(h.begin() + gas, h.begin() + slug + 1);
  if (!(dip < 0.5 * std::min(h[gas], h[slug]))) {
    r.slugs_reason = "nu is not bimodal: no bin between the gas peak at nu " +
                     fmt_number(gas * kHistogramBin) + " and the dense peak at " +
                     fmt_number(slug * kHistogramBin) + " holds less than half the lower peak";
    return;
  }
  r.slugs = true;
  r.slugs_reason = fmt_share("cells with nu >= 0.6", r.dense_share, "at least 5 %") +
                   ", bimodal (gas peak at nu " + fmt_number(gas * kHistogramBin) +
                   ", dense peak at " + fmt_number(slug * kHistogramBin) + ")";
}

bool explains(double c, double c_err, const Estimate& x) {
  return std::abs(c - x.value) <= kAgreeSigmas * std::hypot(c_err, x.err);
}

// Core velocity, slug and gas states and the shock speed, per block; the verdicts.
void slug_states(const Field& F, WaveAnalysis& r) {
  struct Sums {
    double core_nu = 0, core_j = 0, gas_nu = 0, gas_j = 0;
    std::size_t core = 0, gas = 0;
  };
  std::vector<Sums> blocks(F.B);
  for (int b = 0; b < F.B; ++b)
    for (std::size_t t = std::size_t(b) * F.T; t < std::size_t(b + 1) * F.T; ++t)
      for (int m = 0; m < F.M; ++m) {
        const double v = F.nu(t, m), jv = F.j(t, m);
        Sums& s = blocks[b];
        if (v >= kDenseNu) s.core_nu += v, s.core_j += jv, ++s.core;
        if (v < kGasNu) s.gas_nu += v, s.gas_j += jv, ++s.gas;
      }
  Sums all;
  for (const Sums& s : blocks) {
    all.core_nu += s.core_nu, all.core_j += s.core_j, all.core += s.core;
    all.gas_nu += s.gas_nu, all.gas_j += s.gas_j, all.gas += s.gas;
  }
  r.core_cells = all.core;
  r.gas_cells = all.gas;
  // A state without cells is NaN (0 / 0), and so is the shock speed that needs it.
  const auto states = [](const Sums& s) {
    const double core = double(s.core), gas = double(s.gas);
    const double ns = s.core ? s.core_nu / core : kNaN, js = s.core ? s.core_j / core : kNaN;
    const double ng = s.gas ? s.gas_nu / gas : kNaN, jg = s.gas ? s.gas_j / gas : kNaN;
    const double u = s.core ? s.core_j / s.core_nu : kNaN;
    return std::array<double, 6>{u, ns, js, ng, jg, (js - jg) / (ns - ng)};
  };
  std::array<std::vector<double>, 6> per_block;
  bool every_block = true;
  for (const Sums& s : blocks) {
    every_block = every_block && s.core > 0 && s.gas > 0;
    const std::array<double, 6> v = states(s);
    for (int q = 0; q < 6; ++q) per_block[q].push_back(v[q]);
  }
  const std::array<double, 6> pooled = states(all);
  Estimate* out[6] = {&r.core_velocity, &r.slug_nu, &r.slug_j, &r.gas_nu, &r.gas_j, &r.shock_speed};
  for (int q = 0; q < 6; ++q) *out[q] = {pooled[q], mean_and_error(per_block[q]).second};

  if (r.wave_class != WaveClass::travelling) {
    r.slug_nature_reason = std::string("the band is classed ") + wave_class_name(r.wave_class) +
                           ", not travelling waves";
    return;
  }
  if (!r.slugs) {
    r.slug_nature_reason = "the band has no slugs (" + r.slugs_reason + ")";
    return;
  }
  if (!every_block) {
    r.slug_nature_reason = "some block has no core cells (nu >= 0.6) or no gas cells (nu < 0.3)";
    return;
  }
  const double c = r.phase_speed, e = r.phase_speed_err;
  r.core_explains = explains(c, e, r.core_velocity);
  r.shock_explains = explains(c, e, r.shock_speed);
  r.kinematic_explains = explains(c, e, {r.kinematic_speed, r.kinematic_speed_err});
  r.slug_nature = r.core_explains ? SlugNature::moving_cluster : SlugNature::kinematic_wave;
  r.slug_nature_reason =
      r.core_explains ? "the core velocity equals the phase speed within 3 combined errors"
                      : "the core velocity differs from the phase speed by more than 3 combined "
                        "errors: disks pass through the slugs";
}

// Runs of adjacent columns (periodic) with nu >= nu_dense at least kSlugLength long, in one row.
int dense_runs(const Field& F, std::size_t row) {
  const int need = std::max(1, int(std::ceil(kSlugLength / F.f.dx - 1e-9)));
  int start = -1;  // a column that is not dense: runs are counted from there, so none wraps
  for (int m = 0; m < F.M && start < 0; ++m)
    if (F.nu(row, m) < kDenseNu) start = m;
  if (start < 0) return 1;  // the whole row is dense: one slug
  int runs = 0, length = 0;
  for (int i = 1; i <= F.M; ++i) {
    const bool dense = F.nu(row, (start + i) % F.M) >= kDenseNu;
    if (dense) ++length;
    if ((!dense || i == F.M) && length > 0) runs += length >= need, length = 0;
  }
  return runs;
}

// Growth rates per k from S per window, and the slugs per length per window.
void growth(const Field& F, WaveAnalysis& r) {
  const int G = r.growth_windows, nk = F.nk;
  r.window_time.resize(G);
  for (int w = 0; w < G; ++w)
    r.window_time[w] = (w * r.window_rows + 0.5 * (r.window_rows - 1)) * F.f.dt;
  r.growth_rate.assign(nk, kNaN);
  r.growth_rate_err.assign(nk, kNaN);
  r.growth_fit_windows.assign(nk, 0);
  for (int n = 0; n < nk; ++n) {
    int last = 0;  // the window of the largest S_w: the linear stage ends there
    for (int w = 1; w < G; ++w)
      if (r.S_window[std::size_t(w) * nk + n] > r.S_window[std::size_t(last) * nk + n]) last = w;
    const int m = last + 1;
    r.growth_fit_windows[n] = m;
    if (m < kGrowthFitWindows) continue;
    double st = 0, sy = 0, stt = 0, sty = 0;
    bool positive = true;
    for (int w = 0; w < m; ++w) {
      const double S = r.S_window[std::size_t(w) * nk + n];
      positive = positive && S > 0;
      const double t = r.window_time[w], y = std::log(S);
      st += t, sy += y, stt += t * t, sty += t * y;
    }
    if (!positive) continue;
    const double d = m * stt - st * st, slope = (m * sty - st * sy) / d;
    const double intercept = (sy - slope * st) / m;
    double rss = 0;
    for (int w = 0; w < m; ++w) {
      const double e =
          std::log(r.S_window[std::size_t(w) * nk + n]) - intercept - slope * r.window_time[w];
      rss += e * e;
    }
    r.growth_rate[n] = slope / 2;
    r.growth_rate_err[n] = 0.5 * std::sqrt(rss / (m - 2) * m / d);
  }
  r.fastest_growth_wavelength = r.fastest_growth_rate = r.fastest_growth_rate_err = kNaN;
  // Only modes that grow by more than 3 errors compete: in a steady field every S_w scatters, and
  // the largest of many noisy slopes would otherwise pass for the fastest growth.
  for (int n = 0; n < nk && eligible(r, F.o, n); ++n)
    if (!(r.growth_rate[n] <= r.fastest_growth_rate) &&
        r.growth_rate[n] > kAgreeSigmas * r.growth_rate_err[n]) {
      r.fastest_growth_rate = r.growth_rate[n];
      r.fastest_growth_rate_err = r.growth_rate_err[n];
      r.fastest_growth_wavelength = 2 * kPi / r.k[n];
    }
  r.slugs_per_length.assign(G, 0.0);
  for (int w = 0; w < G; ++w) {
    double runs = 0;
    for (int t = 0; t < r.window_rows; ++t)
      runs += dense_runs(F, std::size_t(w) * r.window_rows + t);
    r.slugs_per_length[w] = runs / r.window_rows / r.length;
  }
}

void classify(WaveAnalysis& r) {
  const double S = r.S_max_over_noise;
  if (!(S > kWeakS)) {
    r.wave_class = WaveClass::none;
    r.class_reason = "S_max/S_noise " + fmt_number(S) + " <= 3";
  } else if (S <= kStructureS) {
    r.wave_class = WaveClass::weak;
    r.class_reason = "3 < S_max/S_noise " + fmt_number(S) + " <= 20";
  } else if (!(r.coherence >= kCoherent)) {
    r.wave_class = WaveClass::structure;
    r.class_reason = "S_max/S_noise " + fmt_number(S) + " > 20 but coherence " +
                     fmt_number(r.coherence) + " < 0.5: the pattern does not keep its phase";
  } else if (!(std::abs(r.phase_speed) > kAgreeSigmas * r.phase_speed_err)) {
    r.wave_class = WaveClass::structure;
    r.class_reason = "coherent (" + fmt_number(r.coherence) + ") but the phase speed " +
                     fmt_number(r.phase_speed) + " +- " + fmt_number(r.phase_speed_err) +
                     " is within 3 errors of 0: the pattern stands in the lab";
  } else if (!(r.phase_step < kMaxPhaseStep)) {
    r.wave_class = WaveClass::structure;
    r.class_reason = "the phase moves " + fmt_number(r.phase_step) +
                     " rad per sample (>= pi/2): its speed may be aliased";
  } else {
    r.wave_class = WaveClass::travelling;
    r.class_reason = "S_max/S_noise " + fmt_number(S) + " > 20, coherence " +
                     fmt_number(r.coherence) + " >= 0.5, phase speed nonzero by more than 3 errors";
  }
}

}  // namespace

const char* wave_class_name(WaveClass c) {
  switch (c) {
    case WaveClass::none:
      return "none";
    case WaveClass::weak:
      return "weak";
    case WaveClass::structure:
      return "structure";
    case WaveClass::travelling:
      return "travelling waves";
  }
  return "?";
}

const char* slug_nature_name(SlugNature n) {
  switch (n) {
    case SlugNature::undetermined:
      return "undetermined";
    case SlugNature::moving_cluster:
      return "moving cluster";
    case SlugNature::kinematic_wave:
      return "kinematic wave";
  }
  return "?";
}

WaveAnalysis analyse_waves(const WaveFieldView& f, const WaveAnalysisOptions& o) {
  validate(f, o);
  const Field F(f, o);
  WaveAnalysis r;
  r.blocks = F.B;
  r.block_rows = F.T;
  r.rows = f.rows;
  r.columns = f.columns;
  r.dx = f.dx;
  r.dt = f.dt;
  r.length = F.M * f.dx;
  r.frame_velocity = f.frame_velocity;
  // At least 2 rows per window (validate leaves >= 16 rows used, so >= 8 windows).
  r.growth_windows = std::min(o.growth_windows, int(F.used / 2));
  r.window_rows = int(F.used / std::size_t(r.growth_windows));
  Transforms X(F);
  mean_flow(F, r);
  spectrum(F, X, r);
  structure_maximum(F, r);
  dominant_mode(F, X, r);
  kinematic_speed(F, r);
  classify(r);
  slug_verdict(F, r);
  slug_states(F, r);
  growth(F, r);
  return r;
}

std::vector<Observable> wave_observables(const WaveAnalysis& a, const std::string& prefix) {
  const std::string p = prefix.empty() ? "" : prefix + "/";
  const std::size_t nk = a.k.size(), nw = a.omega.size();
  std::vector<Observable> v;
  const auto array = [&](const char* name, std::vector<std::size_t> shape,
                         std::vector<double> values, const char* unit, std::string description) {
    v.push_back(
        Observable{p + name, std::move(shape), std::move(values), unit, std::move(description)});
  };
  const auto scalar = [&](const char* name, double value, const char* unit,
                          std::string description) {
    array(name, {}, {value}, unit, std::move(description));
  };
  array("k", {nk}, a.k, unit::inverse_length, "wavenumbers 2 pi n / L, n = 1 .. columns / 2");
  array("S", {nk}, a.S, "1",
        "static structure factor of the column counts, <|a_k|^2> / <N>, a_k = sum dc e^{-ikx}");
  array("S_noise", {nk}, a.S_noise, "1",
        "S(k) of uncorrelated disks split exactly into the same columns");
  array("S_over_noise", {nk}, a.S_over_noise, "1", "S(k) / S_noise(k)");
  array("omega", {nw}, a.omega, unit::rate,
        "angular frequencies in the frame of the columns, negative to positive; lab: omega + k "
        "frame_velocity");
  array("power", {nk, nw}, a.power, "1",
        "space-time spectrum [k][omega]: Hann-windowed |FFT|^2 / (T sum h^2 <N>), block mean; "
        "sum over omega ~ S(k)");
  scalar("frame_velocity", a.frame_velocity, unit::velocity, "velocity of the columns' frame");
  scalar("mean_count", a.mean_count, "1", "mean number of disks in the band");
  scalar("mean_nu", a.mean_nu, "1", "mean area fraction of the band");
  scalar("S_max_over_noise", a.S_max_over_noise, "1",
         "largest S / S_noise among wavelengths >= lambda_min");
  scalar("S_max_wavelength", a.S_max_wavelength, unit::length, "wavelength of S_max_over_noise");
  scalar("wavelength", a.wavelength, unit::length,
         "wavelength of the dominant mode (largest sum_omega power, wavelength >= lambda_min)");
  scalar("phase_speed", a.phase_speed, unit::velocity,
         "lab-frame phase speed of the dominant mode, mean over blocks of its phase slope");
  scalar("phase_speed_err", a.phase_speed_err, unit::velocity, "standard error over blocks");
  scalar("omega_peak", a.omega_peak, unit::rate,
         "lab-frame frequency of the dominant mode's spectral peak");
  scalar("power_fraction", a.power_fraction, "1",
         "share of the dominant mode's power in its peak omega bin and the two next to it");
  scalar("mean_flow", a.mean_flow, unit::velocity, "sum j / sum nu over the field (lab frame)");
  scalar("mean_flow_err", a.mean_flow_err, unit::velocity, "standard error over blocks");
  scalar("kinematic_window", a.kinematic_window * a.dx, unit::length,
         "window length of the j(nu) fit");
  scalar("kinematic_speed", a.kinematic_speed, unit::velocity,
         "dj/dnu at the mean nu of a quadratic least-squares fit of windowed j(nu), lab frame");
  scalar("kinematic_speed_err", a.kinematic_speed_err, unit::velocity,
         "standard error over blocks");
  scalar("coherence", a.coherence, "1",
         "min over lags of 1 .. block_rows rows of |sum a(t+tau) a*(t)| / sum |a(t+tau)||a(t)| "
         "of the dominant mode");
  scalar("coherence_lag", a.coherence_lag * a.dt, unit::time,
         "the lag where the coherence is smallest");
  scalar("phase_step", a.phase_step, "1",
         "radians the dominant mode's phase moves per sample, frame of the columns");
  scalar("class", double(int(a.wave_class)), "1",
         "0 none, 1 weak, 2 structure, 3 travelling waves (docs/model.md#density-waves)");
  scalar("slugs", a.slugs ? 1 : 0, "1", "1: the band has slugs (dense share and bimodal nu)");
  scalar("dense_share", a.dense_share, "1", "share of cells with nu >= 0.6");
  array("nu_histogram", {std::size_t(kHistogramBins)},
        std::vector<double>(a.nu_histogram.begin(), a.nu_histogram.end()), "1",
        "share of the cells (row, column) with nu in [0.05 i, 0.05 (i + 1)), the last bin open");
  const auto estimate = [&](const char* name, const Estimate& e, const char* unit,
                            const std::string& description) {
    scalar(name, e.value, unit, description);
    scalar((std::string(name) + "_err").c_str(), e.err, unit, "standard error over blocks");
  };
  estimate("core_velocity", a.core_velocity, unit::velocity,
           "sum j / sum nu over the cells with nu >= 0.6: mean lab velocity in the slug cores");
  estimate("slug_nu", a.slug_nu, "1", "mean nu of the cells with nu >= 0.6");
  estimate("slug_j", a.slug_j, unit::velocity, "mean j of the cells with nu >= 0.6");
  estimate("gas_nu", a.gas_nu, "1", "mean nu of the cells with nu < 0.3");
  estimate("gas_j", a.gas_j, unit::velocity, "mean j of the cells with nu < 0.3");
  estimate("shock_speed", a.shock_speed, unit::velocity,
           "(j_slug - j_gas) / (nu_slug - nu_gas), the chord of j(nu)");
  scalar("slug_nature", double(int(a.slug_nature)), "1",
         "0 undetermined, 1 moving cluster (core velocity = phase speed), 2 kinematic wave");
  const std::size_t G = a.window_time.size();
  array("growth/time", {G}, a.window_time, unit::time,
        "mid time of each window from the first used row");
  array("growth/S", {G, nk}, a.S_window, "1", "S(k) in each window [window][k]");
  array("growth/rate", {nk}, a.growth_rate, unit::rate,
        "half the slope of ln S_w(k) against time up to its largest window (linear stage)");
  array("growth/rate_err", {nk}, a.growth_rate_err, unit::rate, "standard error of the fit");
  scalar("growth/fastest_wavelength", a.fastest_growth_wavelength, unit::length,
         "wavelength of the largest growth rate (>= lambda_min)");
  scalar("growth/fastest_rate", a.fastest_growth_rate, unit::rate, "that growth rate");
  scalar("growth/fastest_rate_err", a.fastest_growth_rate_err, unit::rate, "its standard error");
  array("growth/slugs_per_length", {G}, a.slugs_per_length, unit::inverse_length,
        "runs of >= 5 d of columns with nu >= 0.6 per row, over L, in each window");
  return v;
}

namespace {
nlohmann::ordered_json number(double x) {
  return std::isfinite(x) ? nlohmann::ordered_json(x) : nlohmann::ordered_json(nullptr);
}
nlohmann::ordered_json numbers(const std::vector<double>& v) {
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  for (double x : v) out.push_back(number(x));
  return out;
}
}  // namespace

nlohmann::ordered_json wave_json(const WaveAnalysis& a, int bin_lo, int bin_hi) {
  nlohmann::ordered_json j;
  j["bins"] = {bin_lo, bin_hi};
  j["class"] = wave_class_name(a.wave_class);
  j["slugs"] = a.slugs;
  j["S_max_over_noise"] = number(a.S_max_over_noise);
  j["wavelength"] = number(a.wavelength);
  j["coherence"] = number(a.coherence);
  j["phase_speed"] = number(a.phase_speed);
  j["phase_speed_err"] = number(a.phase_speed_err);
  j["mean_flow"] = number(a.mean_flow);
  j["mean_flow_err"] = number(a.mean_flow_err);
  j["power_fraction"] = number(a.power_fraction);
  j["kinematic_speed"] = number(a.kinematic_speed);
  j["kinematic_speed_err"] = number(a.kinematic_speed_err);
  return j;
}

nlohmann::ordered_json wave_report_json(const WaveAnalysis& a, int bin_lo, int bin_hi) {
  using J = nlohmann::ordered_json;
  const bool travelling = a.wave_class == WaveClass::travelling;
  const J blocks = {{"blocks", a.blocks}, {"block_rows", a.block_rows}, {"columns", a.columns}};
  const J all_rows = {{"rows", a.blocks * a.block_rows}, {"columns", a.columns}};
  const auto value = [](double v, const char* unit, const J& counts) {
    return J{{"value", number(v)}, {"unit", unit}, {"counts", counts}};
  };
  const auto with_err = [](double v, double e, const char* unit, const J& counts) {
    return J{{"value", number(v)}, {"err", number(e)}, {"unit", unit}, {"counts", counts}};
  };
  J j;
  j["bins"] = {bin_lo, bin_hi};
  j["counts"] = {{"rows_stored", a.rows},        {"rows_used", a.blocks * a.block_rows},
                 {"columns", a.columns},         {"blocks", a.blocks},
                 {"block_rows", a.block_rows},   {"growth_windows", a.growth_windows},
                 {"window_rows", a.window_rows}, {"core_cells", a.core_cells},
                 {"gas_cells", a.gas_cells}};
  j["class"] = wave_class_name(a.wave_class);
  j["class_reason"] = a.class_reason;
  j["slugs"] = a.slugs;
  j["slugs_reason"] = a.slugs_reason;
  j["S_max_over_noise"] = value(a.S_max_over_noise, "1", all_rows);
  j["S_max_wavelength"] = value(a.S_max_wavelength, unit::length, all_rows);
  j["wavelength"] = value(a.wavelength, unit::length, all_rows);
  j["coherence"] = value(a.coherence, "1",
                         {{"rows", a.blocks * a.block_rows},
                          {"lags", a.block_rows},
                          {"pairs_at_longest_lag", (a.blocks - 1) * a.block_rows}});
  j["power_fraction"] = value(a.power_fraction, "1", blocks);
  j["phase_step"] = value(a.phase_step, "1", blocks);
  j["mode_phase_speed"] = with_err(a.phase_speed, a.phase_speed_err, unit::velocity, blocks);
  if (travelling) {
    j["phase_speed"] = with_err(a.phase_speed, a.phase_speed_err, unit::velocity, blocks);
  } else {
    j["phase_speed"] = nullptr;
    j["phase_speed_why_not"] =
        std::string("classed ") + wave_class_name(a.wave_class) + ": " + a.class_reason;
  }
  j["mean_flow"] = with_err(a.mean_flow, a.mean_flow_err, unit::velocity, blocks);
  j["mean_nu"] = value(a.mean_nu, "1", all_rows);
  j["mean_count"] = value(a.mean_count, "1", all_rows);
  j["kinematic_speed"] =
      with_err(a.kinematic_speed, a.kinematic_speed_err, unit::velocity,
               {{"blocks", a.blocks},
                {"block_rows", a.block_rows},
                {"windows_per_row", a.kinematic_window > 0 ? a.columns / a.kinematic_window : 0},
                {"window_columns", a.kinematic_window}});
  j["dense_share"] = value(a.dense_share, "1", all_rows);
  j["nu_histogram"] = {{"bin_width", kHistogramBin},
                       {"share", numbers({a.nu_histogram.begin(), a.nu_histogram.end()})},
                       {"unit", "1"},
                       {"counts", all_rows}};
  const J core = {{"blocks", a.blocks}, {"cells", a.core_cells}};
  const J gas = {{"blocks", a.blocks}, {"cells", a.gas_cells}};
  const auto est = [&](const Estimate& e, const char* unit, const J& counts) {
    return with_err(e.value, e.err, unit, counts);
  };
  J slugs;
  slugs["core_velocity"] = est(a.core_velocity, unit::velocity, core);
  slugs["slug_nu"] = est(a.slug_nu, "1", core);
  slugs["slug_j"] = est(a.slug_j, unit::velocity, core);
  slugs["gas_nu"] = est(a.gas_nu, "1", gas);
  slugs["gas_j"] = est(a.gas_j, unit::velocity, gas);
  slugs["shock_speed"] =
      est(a.shock_speed, unit::velocity,
          {{"blocks", a.blocks}, {"core_cells", a.core_cells}, {"gas_cells", a.gas_cells}});
  slugs["nature"] = slug_nature_name(a.slug_nature);
  slugs["nature_reason"] = a.slug_nature_reason;
  if (a.slug_nature != SlugNature::undetermined)
    slugs["explains_phase_speed"] = {{"core_velocity", a.core_explains},
                                     {"shock_speed", a.shock_explains},
                                     {"kinematic_speed", a.kinematic_explains}};
  j["slug_states"] = std::move(slugs);
  const J windows = {
      {"windows", a.growth_windows}, {"window_rows", a.window_rows}, {"columns", a.columns}};
  J g;
  g["time"] = {{"values", numbers(a.window_time)}, {"unit", unit::time}};
  g["k"] = {{"values", numbers(a.k)}, {"unit", unit::inverse_length}};
  J S = J::array();  // [window][k], as in run.h5
  const std::size_t nk = a.k.size();
  for (std::size_t w = 0; w < a.window_time.size(); ++w)
    S.push_back(numbers({a.S_window.begin() + w * nk, a.S_window.begin() + (w + 1) * nk}));
  g["S"] = {{"values", std::move(S)}, {"unit", "1"}, {"counts", windows}};
  g["rate"] = {{"values", numbers(a.growth_rate)},
               {"err", numbers(a.growth_rate_err)},
               {"fit_windows", a.growth_fit_windows},
               {"unit", unit::rate}};
  g["fastest_wavelength"] = value(a.fastest_growth_wavelength, unit::length, windows);
  g["fastest_rate"] =
      with_err(a.fastest_growth_rate, a.fastest_growth_rate_err, unit::rate, windows);
  g["slugs_per_length"] = {
      {"values", numbers(a.slugs_per_length)}, {"unit", unit::inverse_length}, {"counts", windows}};
  g["counts"] = windows;
  j["growth"] = std::move(g);
  return j;
}

}  // namespace gpf
