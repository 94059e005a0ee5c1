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

WaveAnalysis analyse_waves(const WaveFieldView& f, const WaveAnalysisOptions& o) {
  validate(f, o);
  const int M = f.columns, B = o.blocks, T = f.rows / B, nk = M / 2, nc = M / 2 + 1;
  const std::size_t used = std::size_t(B) * T;
  const double count_per_nu = f.dx * f.band_height / kDiskArea;
  const auto at = [M](const double* field, std::size_t row, int m) { return field[row * M + m]; };

  WaveAnalysis r;
  r.blocks = B;
  r.block_rows = T;
  r.dx = f.dx;
  r.length = M * f.dx;
  r.frame_velocity = f.frame_velocity;

  // --- means and the mean flow --------------------------------------------------------------
  std::vector<double> nu_b(B, 0.0), j_b(B, 0.0);
  for (int b = 0; b < B; ++b)
    for (std::size_t t = std::size_t(b) * T; t < std::size_t(b + 1) * T; ++t)
      for (int m = 0; m < M; ++m) nu_b[b] += at(f.nu, t, m), j_b[b] += at(f.j, t, m);
  double nu_sum = 0, j_sum = 0;
  for (int b = 0; b < B; ++b) nu_sum += nu_b[b], j_sum += j_b[b];
  r.mean_nu = nu_sum / (double(used) * M);
  r.mean_count = nu_sum * count_per_nu / double(used);
  std::vector<double> u_b(B);
  for (int b = 0; b < B; ++b) u_b[b] = nu_b[b] > 0 ? j_b[b] / nu_b[b] : kNaN;
  r.mean_flow = nu_sum > 0 ? j_sum / nu_sum : kNaN;
  r.mean_flow_err = mean_and_error(u_b).second;

  // --- static structure factor and spectrum -------------------------------------------------
  r.k.resize(nk);
  for (int n = 1; n <= nk; ++n) r.k[n - 1] = 2 * kPi * n / r.length;
  r.S_noise = structure_factor_noise(r.k, f.dx);
  r.omega.resize(T);
  for (int i = 0; i < T; ++i) r.omega[i] = 2 * kPi * (i - T / 2) / (T * f.dt);
  std::vector<double> hann(T);
  double hann2 = 0;
  for (int t = 0; t < T; ++t) {
    hann[t] = 0.5 * (1 - std::cos(2 * kPi * t / T));
    hann2 += hann[t] * hann[t];
  }

  FftwArray<double> in(std::size_t(T) * M);
  FftwArray<fftw_complex> out(std::size_t(T) * nc);
  std::unique_ptr<Plan> along_x, along_t;
  {
    std::lock_guard lock(planner_mutex());
    // Rows along x (r2c, e^{-i k x}), then columns along t with e^{+i omega t} (FFTW_BACKWARD)
    // in place; FFTW_ESTIMATE neither touches the arrays nor depends on timings.
    along_x = std::make_unique<Plan>(fftw_plan_many_dft_r2c(1, &M, T, in.p, nullptr, 1, M, out.p,
                                                            nullptr, 1, nc, FFTW_ESTIMATE));
    along_t = std::make_unique<Plan>(fftw_plan_many_dft(
        1, &T, nc, out.p, nullptr, nc, 1, out.p, nullptr, nc, 1, FFTW_BACKWARD, FFTW_ESTIMATE));
  }
  // Block b's count fluctuations into `in`, and their transform along x into `out`.
  const auto transform_block = [&](int b) {
    for (int t = 0; t < T; ++t) {
      const std::size_t row = std::size_t(b) * T + t;
      double mean = 0;
      for (int m = 0; m < M; ++m) mean += at(f.nu, row, m);
      mean = mean * count_per_nu / M;
      for (int m = 0; m < M; ++m)
        in.p[std::size_t(t) * M + m] = at(f.nu, row, m) * count_per_nu - mean;
    }
    fftw_execute(along_x->p);
  };

  std::vector<double> s_sum(nk, 0.0);
  r.power.assign(std::size_t(nk) * T, 0.0);
  for (int b = 0; b < B; ++b) {
    transform_block(b);
    for (int t = 0; t < T; ++t)
      for (int n = 1; n <= nk; ++n) {
        fftw_complex& z = out.p[std::size_t(t) * nc + n];
        s_sum[n - 1] += z[0] * z[0] + z[1] * z[1];
        z[0] *= hann[t];
        z[1] *= hann[t];
      }
    fftw_execute(along_t->p);
    for (int n = 1; n <= nk; ++n)
      for (int i = 0; i < T; ++i) {
        const fftw_complex& z = out.p[std::size_t((i - T / 2 + T) % T) * nc + n];
        r.power[std::size_t(n - 1) * T + i] += z[0] * z[0] + z[1] * z[1];
      }
  }
  // Phases of x_m = (m + 1/2) dx instead of m dx change no modulus, so the FFTs are used as is.
  r.S.resize(nk);
  r.S_over_noise.resize(nk);
  for (int n = 0; n < nk; ++n) {
    r.S[n] = s_sum[n] / (double(used) * r.mean_count);
    r.S_over_noise[n] = r.S[n] / r.S_noise[n];
  }
  for (double& p : r.power) p /= B * T * hann2 * r.mean_count;

  // Wavelengths L / n >= lambda_min; the relative slack keeps L / n == lambda_min in.
  const auto eligible = [&](int n) { return r.length / (n + 1) >= o.lambda_min * (1 - 1e-12); };
  r.S_max_over_noise = r.S_max_wavelength = kNaN;
  for (int n = 0; n < nk && eligible(n); ++n) {
    const double v = r.S_over_noise[n];
    if (std::isnan(v) || v <= r.S_max_over_noise)
      continue;  // v <= NaN is false: the first value is taken
    r.S_max_over_noise = v;
    r.S_max_wavelength = r.length / (n + 1);
  }

  // --- dominant mode ------------------------------------------------------------------------
  r.wavelength = r.phase_speed = r.phase_speed_err = r.omega_peak = r.power_fraction = kNaN;
  double best = 0;
  std::vector<double> total(nk, 0.0);
  for (int n = 0; n < nk; ++n)
    for (int i = 0; i < T; ++i) total[n] += r.power[std::size_t(n) * T + i];
  for (int n = 0; n < nk && eligible(n); ++n)
    if (total[n] > best) best = total[n], r.mode = n;
  if (r.mode >= 0) {
    const int n = r.mode;
    const double k = r.k[n];
    r.wavelength = 2 * kPi / k;
    const double* p = &r.power[std::size_t(n) * T];
    const int peak = int(std::max_element(p, p + T) - p);
    r.power_fraction = (p[(peak + T - 1) % T] + p[peak] + p[(peak + 1) % T]) / total[n];
    r.omega_peak = r.omega[peak] + k * f.frame_velocity;
    // Phase slope per block: a line through the unwrapped phase, t centred on the block.
    Eigen::MatrixXd design(T, 2);
    for (int t = 0; t < T; ++t) design(t, 0) = 1, design(t, 1) = (t - 0.5 * (T - 1)) * f.dt;
    const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(design);
    Eigen::VectorXd phase(T);
    std::vector<double> c_b(B);
    for (int b = 0; b < B; ++b) {
      transform_block(b);
      double prev = 0;
      for (int t = 0; t < T; ++t) {
        const fftw_complex& z = out.p[std::size_t(t) * nc + n + 1];
        const double raw = std::atan2(z[1], z[0]);
        phase(t) = t == 0 ? raw : phase(t - 1) + std::remainder(raw - prev, 2 * kPi);
        prev = raw;
      }
      const double omega_frame = -qr.solve(phase)(1);
      c_b[b] = omega_frame / k + f.frame_velocity;
    }
    std::tie(r.phase_speed, r.phase_speed_err) = mean_and_error(c_b);
  }

  // --- kinematic waves: j(nu) on windows of W columns --------------------------------------
  const int W =
      o.kinematic_window > 0 ? o.kinematic_window : std::clamp(int(std::lround(5 / f.dx)), 1, M);
  r.kinematic_window = W;
  const int windows = M / W;
  std::vector<double> nu_w(used * windows), j_w(used * windows);
  for (std::size_t t = 0; t < used; ++t)
    for (int w = 0; w < windows; ++w) {
      double sn = 0, sj = 0;
      for (int m = w * W; m < (w + 1) * W; ++m) sn += at(f.nu, t, m), sj += at(f.j, t, m);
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
  std::vector<double> b_b(B);
  for (int b = 0; b < B; ++b) {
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
  return v;
}

nlohmann::ordered_json wave_json(const WaveAnalysis& a, int bin_lo, int bin_hi) {
  const auto number = [](double x) {
    return std::isfinite(x) ? nlohmann::ordered_json(x) : nlohmann::ordered_json(nullptr);
  };
  nlohmann::ordered_json j;
  j["bins"] = {bin_lo, bin_hi};
  j["S_max_over_noise"] = number(a.S_max_over_noise);
  j["wavelength"] = number(a.wavelength);
  j["phase_speed"] = number(a.phase_speed);
  j["phase_speed_err"] = number(a.phase_speed_err);
  j["mean_flow"] = number(a.mean_flow);
  j["power_fraction"] = number(a.power_fraction);
  j["kinematic_speed"] = number(a.kinematic_speed);
  j["kinematic_speed_err"] = number(a.kinematic_speed_err);
  return j;
}

}  // namespace gpf
