#pragma once
// Density waves in one band of the channel, from its space-time fields of area fraction and
// flux: the static structure factor against its ideal-gas level, the space-time spectrum, the
// dominant travelling mode and its phase speed, and the kinematic-wave speed of the local
// flux-density relation (Lee & Leibig 1994). Pure functions of the arrays, so that tests can feed
// known waves.
//
// Definitions (units d = m = g = 1). Rows r are times t_r = r dt, columns m are x_m = (m + 1/2) dx
// in the frame of the columns, L = columns dx. The count of a column is
// c = nu dx band_height / (pi / 4), the (fractional) number of disks in it; dc = c minus its row
// mean. k_n = 2 pi n / L for n = 1 .. columns / 2; a_k(t) = sum_m dc_m(t) e^{-i k x_m}.
// - Rows used. The first blocks * block_rows rows, block_rows = rows / blocks (the remainder at
//   the end is dropped everywhere, so that every quantity comes from the same times). <N> is the
//   mean over the used rows of sum_m c_m, the number of disks in the band.
// - Static structure factor S(k) = <|a_k|^2> / <N>, averaged over the used rows. S_noise(k) is its
//   exact value for uncorrelated disks: E |sum_m w(x_m - x) e^{-i k x_m}|^2 for one disk centre x
//   uniform along the channel, w(u) the fraction of a disk centred at 0 lying in
//   [u - dx / 2, u + dx / 2] (circle segments). It is 1 at small k and falls with the disk's
//   form factor and the column average at large k.
// - Spectrum. Each block b (block_rows = T rows) gives
//     P_b(k, omega) = |sum_t h_t a_k(t) e^{+i omega t}|^2 / (T sum_t h_t^2 <N>),
//   t relative to the block's first row, h_t = (1 - cos(2 pi t / T)) / 2 the periodic Hann window
//   (x is periodic: no window along x). power = the mean of P_b over the blocks. The sign of the
//   exponent puts a wave cos(k x - omega t) at omega > 0 for k > 0. By Parseval
//   sum_omega P(k, omega) is the Hann-weighted time average of |a_k|^2 / <N>, i.e. ~S(k).
//   omega_i = 2 pi (i - T / 2) / (T dt), i = 0 .. T - 1 (integer T / 2: fftshifted, negative to
//   positive), in the frame of the columns; in the lab omega_lab = omega + k frame_velocity.
// - Dominant mode: the k with wavelength L / n >= lambda_min and the largest sum_omega P(k, omega)
//   (ties: the smaller k). Per block, the unwrapped phase of a_k(t) (unwindowed) is fitted by a
//   least-squares line; omega_frame = -slope, c_b = omega_frame / k + frame_velocity. phase_speed
//   = mean of c_b, phase_speed_err = std(c_b) / sqrt(blocks) (std with blocks - 1). Only
//   meaningful if |omega_frame dt| < pi (unaliased sampling).
//   power_fraction = (P(k, omega_{i-1}) + P(k, omega_i) + P(k, omega_{i+1})) / sum_omega P(k,
//   omega) with i the first omega of the largest P(k, .) and its neighbours taken cyclically (the
//   DFT is periodic in omega): the share of the Hann main lobe. An on-bin pure wave gives 1, a pure
//   wave half-way between bins 0.98; noise spread over all omega gives ~3 / T. omega_peak = omega_i
//   + k frame_velocity (lab). A block shorter than the mode's period in the frame puts all its
//   power in the central bins whatever the mode does, so the class rests on the coherence instead.
// - mean_flow U = sum j / sum nu over the used field (j is lab-frame: a lab-frame velocity);
//   mean_flow_err = std / sqrt(blocks) of the same ratio per block.
// - Kinematic waves. nu and j averaged over non-overlapping windows of W = kinematic_window
//   columns starting at column 0 (the last columns % W columns unused); all (window, row) pairs of
//   a block are fitted by least squares with j = a + b (nu - nubar) + c (nu - nubar)^2, nubar =
//   mean nu of the used field. kinematic_speed = b (= dj/dnu at nubar) from all blocks pooled,
//   kinematic_speed_err = std(b_blocks) / sqrt(blocks). Lab frame, like phase_speed.
// - Coherence, classes, slugs, slug states and growth: docs/model.md#density-waves (the criteria
//   there are the constants below). R(tau) = |sum_t a(t + tau) a^*(t)| / sum_t |a(t + tau)||a(t)|
//   over the used rows; coherence = min over tau = 1 .. block_rows.
// An empty band (<N> = 0) or a flat field gives NaN where a quantity is undefined.
// Results are bit-identical from run to run (FFTW_ESTIMATE plans, no threads); the FFTW planner
// is serialised, so analyses may run in parallel threads.
#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "stats/observable.hpp"

namespace gpf {

struct WaveFieldView {
  int rows = 0, columns = 0;   // time samples, columns along x
  double dt = 0;               // time between rows (sqrt(d/g))
  double dx = 0;               // column width (d); columns * dx = L, the channel length
  double band_height = 0;      // height of the band of bins (d); column area = dx * band_height
  double frame_velocity = 0;   // columns are fixed in a frame moving at this velocity along x
                               // (lab x = frame x + frame_velocity * (t - t0)); 0 = lab frame
  const double* nu = nullptr;  // [rows][columns] area fraction in each column at each time
  const double* j = nullptr;   // [rows][columns] flux nu * u_x (lab-frame u_x), sqrt(g d)
};

struct WaveAnalysisOptions {
  double lambda_min = 5;     // d: shortest wavelength for the maximum of S and the dominant mode
  int blocks = 8;            // independent time blocks (>= 2): spectrum average and error bars
  int kinematic_window = 0;  // columns per window of the j(nu) fit; 0 = the number closest to 5 d
  int growth_windows = 16;   // windows of S(k, t) for the growth rates (>= 3; at most rows / 2)
};

// The criteria of docs/model.md#density-waves, fixed before calibration.
inline constexpr double kWeakS = 3;        // S_max/S_noise above this: at least weak
inline constexpr double kStructureS = 20;  // above this: structure or travelling waves
inline constexpr double kCoherent = 0.5;   // coherence at least this: coherent
inline constexpr double kMaxPhaseStep = 1.5707963267948966;  // pi / 2 rad per sample
inline constexpr double kDenseNu = 0.6;                      // nu_dense: the slugs' dense phase
inline constexpr double kGasNu = 0.3;                        // nu_dense / 2: gas cells
inline constexpr double kDenseShare = 0.05;                  // cells with nu >= nu_dense for slugs
inline constexpr double kHistogramBin = 0.05;                // nu histogram bin width on [0, 0.95)
inline constexpr int kHistogramBins = 19;
inline constexpr double kSlugLength = 5;     // d: shortest run of dense columns counted
inline constexpr double kAgreeSigmas = 3;    // "explains": within 3 combined errors
inline constexpr int kGrowthFitWindows = 4;  // fewest windows of a growth fit

enum class WaveClass { none, weak, structure, travelling };
// "none", "weak", "structure", "travelling waves"
const char* wave_class_name(WaveClass c);

// How the slugs move: the same disks with them, or disks passing through.
enum class SlugNature { undetermined, moving_cluster, kinematic_wave };
const char* slug_nature_name(SlugNature n);  // "undetermined", "moving cluster", "kinematic wave"

// A block-averaged number: value from the pooled data, err = std(block values) / sqrt(blocks).
struct Estimate {
  double value = 0, err = 0;
};

struct WaveAnalysis {
  int blocks = 0, block_rows = 0;  // rows used = blocks * block_rows
  double dx = 0, length = 0;       // column width and L (d)
  double dt = 0;                   // time between rows (tau)
  double frame_velocity = 0;       // of the columns (sqrt(g d))
  double mean_count = 0;           // <N>, disks in the band
  double mean_nu = 0;              // nubar

  std::vector<double> k;             // k_n, n = 1 .. columns / 2 (d^-1)
  std::vector<double> S;             // static structure factor per disk
  std::vector<double> S_noise;       // its uncorrelated-disk value
  std::vector<double> S_over_noise;  // S / S_noise
  double S_max_over_noise = 0;       // largest S / S_noise with L / n >= lambda_min
  double S_max_wavelength = 0;       // L / n where it occurs (d)

  std::vector<double> omega;  // block_rows frame frequencies, negative to positive (sqrt(g/d))
  std::vector<double> power;  // [k.size()][omega.size()], the block mean of P_b
  double omega_lab(std::size_t ik, std::size_t iw) const {
    return omega[iw] + k[ik] * frame_velocity;
  }

  int mode = -1;          // index into k of the dominant mode; -1 = none (then NaN below)
  double wavelength = 0;  // 2 pi / k (d)
  double phase_speed = 0, phase_speed_err = 0;  // lab frame (sqrt(g d))
  double omega_peak = 0;                        // lab frame (sqrt(g/d))
  double power_fraction = 0;

  double mean_flow = 0, mean_flow_err = 0;  // (sqrt(g d))

  int kinematic_window = 0;                             // W (columns)
  double kinematic_speed = 0, kinematic_speed_err = 0;  // (sqrt(g d))
  std::array<double, 3> flux_fit{};                     // a, b, c of the pooled j(nu) fit

  // Counts behind the numbers.
  int rows = 0, columns = 0;  // of the field given (rows used: blocks * block_rows)

  // Coherence and class.
  double coherence = 0;   // min over lags of R(tau); NaN without a mode
  int coherence_lag = 0;  // the lag (rows) where it is smallest
  double phase_step = 0;  // |mean omega_frame| dt: radians the phase moves per sample
  WaveClass wave_class = WaveClass::none;
  std::string class_reason;  // why this class (the first criterion that decided it)

  // Slugs, from the pooled nu of the used rows.
  std::array<double, kHistogramBins> nu_histogram{};  // share of cells per bin of width 0.05
  double dense_share = 0;                             // share of cells with nu >= nu_dense
  bool slugs = false;
  std::string slugs_reason;

  // What the slugs are (NaN where a block has no core or gas cells).
  std::size_t core_cells = 0, gas_cells = 0;  // over the used rows
  Estimate core_velocity, slug_nu, slug_j, gas_nu, gas_j, shock_speed;
  bool core_explains = false, shock_explains = false, kinematic_explains = false;
  SlugNature slug_nature = SlugNature::undetermined;
  std::string slug_nature_reason;

  // Growth: S(k) per window of window_rows rows.
  int growth_windows = 0, window_rows = 0;
  std::vector<double> window_time;       // [windows] mid time of each window, from row 0 (tau)
  std::vector<double> S_window;          // [windows][k.size()]
  std::vector<double> growth_rate;       // [k.size()] (tau^-1); NaN: fewer than 4 windows
  std::vector<double> growth_rate_err;   // [k.size()]
  std::vector<int> growth_fit_windows;   // [k.size()] windows in the linear-stage fit
  double fastest_growth_wavelength = 0;  // d
  double fastest_growth_rate = 0, fastest_growth_rate_err = 0;
  std::vector<double> slugs_per_length;  // [windows] dense runs >= 5 d per row, over L (d^-1)
};

// Throws std::invalid_argument naming the offending field and what is allowed.
WaveAnalysis analyse_waves(const WaveFieldView& field, const WaveAnalysisOptions& options = {});

// S_noise(k) for columns of width dx (see the definitions above), by quadrature over the disk
// centre within one column, accurate to ~1e-13.
std::vector<double> structure_factor_noise(const std::vector<double>& k, double dx);

// The analysis as observables under `prefix` ("prefix/k", "prefix/power", ...).
std::vector<Observable> wave_observables(const WaveAnalysis& a, const std::string& prefix);

// The run summary's entry: {"bins": [bin_lo, bin_hi], "class", "slugs", "S_max_over_noise",
// "wavelength" (of the dominant mode), "coherence", "phase_speed", "phase_speed_err" (the
// dominant mode's, whatever the class), "mean_flow", "mean_flow_err", "power_fraction",
// "kinematic_speed", "kinematic_speed_err"}; NaN as null.
nlohmann::ordered_json wave_json(const WaveAnalysis& a, int bin_lo, int bin_hi);

// The full report of `gpf waves --json`: class and slug verdicts with their reasons, every number
// with its unit and error and the counts it comes from; the phase speed of the waves only for
// travelling waves (else null and why not). rows_stored: rows of the field in the file.
nlohmann::ordered_json wave_report_json(const WaveAnalysis& a, int bin_lo, int bin_hi);

}  // namespace gpf
