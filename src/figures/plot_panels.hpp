#pragma once
// The plots of one or several runs in the paper's scalings, as PlotSpecs: velocity
// distributions P(u/σ)/P(0) with the Gaussian, profiles of U_x/sqrt(gW), T/(gW) and ν against
// y/W, g(x) and C_xx(x) per bin, and the power-law tails with their fitted exponents. Used by
// gpf plot (one run) and gpf figures (one series per point of a sweep).
#include <filesystem>
#include <string>
#include <vector>

#include "render/plot/plot.hpp"
#include "stats/observable.hpp"

namespace gpf {

// What the plots need from one run.h5 (docs/file-format.md), arrays per bin row-major.
struct RunData {
  std::filesystem::path path;
  RunScales scales;
  int bins = 0;           // bins across the channel; the paper numbers them 1..bins
  std::vector<double> y;  // bin centres, d
  std::vector<double> Ux, Ux_err, T, T_err, nu, nu_err;
  double length = 0;                 // L, d
  int fluctuation_mean = -1;         // sampling/fluctuation_mean (0 bin_instantaneous), -1 unknown
  std::vector<double> edges_u;       // edges of the stored densities (they widen in the tails)
  std::vector<double> ux, uy;        // bins x (edges_u - 1) densities
  std::vector<double> ux_P0, uy_P0;  // per bin, the density at u = 0
  std::vector<double> edges_cx, cx;  // the lab-frame c_x histogram: edges, bins x densities
  std::vector<double> skew_ux;
  std::vector<double> dx, g, g_err, cxx;  // dx per separation, g and Cxx bins x dx
  // Tail fits per bin: exponent, error and |u|/sigma range (bins x 2) of each tail.
  // The maximum-likelihood alpha on the u_min grid (bins x grid, with its Fisher error) where
  // the run has it (empty otherwise).
  struct Tail {
    std::vector<double> alpha, alpha_err, range, alpha_gaussian;
    std::vector<double> mle_alpha_umin, mle_alpha_umin_err;
  };
  Tail x_pos, x_neg, y_pos, y_neg;
  std::vector<double> mle_umin, mle_alpha_umin_gaussian;  // the grid and a Gaussian's alpha on it
  double Kn = 0;
  // Bin-wise Knudsen numbers: measured (mean free path from the collision rate and mean speed)
  // with its error, and Enskog's formula at the bin's measured nu (empty in runs without them).
  std::vector<double> Kn_bins, Kn_bins_err, Kn_enskog;
  std::string commit;  // /parameters/commit: the gpf build that made the run ("" if unrecorded)
};

// Reads a run; throws std::runtime_error "<file>: <what is missing>" for anything that is not
// a finished gpf result with the datasets above.
RunData load_run(const std::filesystem::path& path);

// One run of a plot's series: its data and its legend text ("bin 5", "ν = 0.3").
struct Labelled {
  const RunData* run;
  std::string label;
};

// One curve: a bin (1-based) of a run, with its legend text. Several bins of one run: the run
// several times with one bin each.
struct BinCurve {
  const RunData* run;
  int bin;  // 1-based
  std::string label;
  bool mirrored = false;  // drawn against -u: P_b(-u), to lay a bin over its mirror image
};
// P(u_i/σ_i)/P(0) of each curve, markers joined by thin lines, log y, with the Gaussian
// exp(-u²/2) dashed. component 'x' or 'y'. log_x: log-log over u > 0 (the paper's figure 2b).
render::PlotSpec vdf_plot(const std::vector<BinCurve>& curves, char component, bool log_x,
                          int height);

// Profile of one field across the channel for each run: "Ux" (U_x/sqrt(gW)), "T" (T/(gW)) or
// "nu", against y/W, with error bars.
// P(c_x) of each curve in the lab frame, c_x in units of sqrt(gW) (or sqrt(T0)), linear axes.
render::PlotSpec cx_plot(const std::vector<BinCurve>& curves, int height);

render::PlotSpec profile_plot(const std::vector<Labelled>& runs, const std::string& field,
                              int height);

// g(x) ("g") or C_xx(x) ("cxx") against x/d for each curve's bin. C_xx of a run centred on the
// bin-instantaneous mean also gets its offset -1/(n-1) per curve, dashed, n the bin's mean number
// of disks nu L h / (pi/4), h = W / bins (stats/channel_statistics.hpp).
render::PlotSpec correlation_plot(const std::vector<BinCurve>& curves, const std::string& which,
                                  int height);

// The tails P(|u|/σ)/P(0) on log-log for u > 0 (filled) and u < 0 (open), with the fitted power
// laws |u|^-α over their fit ranges and α ± error in the legend.
render::PlotSpec tails_plot(const std::vector<BinCurve>& curves, char component, int height);

// One tail's alpha (bin 1-based) on the MLE u_min grid, and the Gaussian's; empty vectors if
// the run has no MLE tails.
const RunData::Tail& run_tail(const RunData& run, char component, bool positive);

// The maximum-likelihood α of one tail against the fit's lower limit u_min for each curve's bin
// (Fisher errors), the α a Gaussian gives on the same grid (dashed) and, if finite, a reference
// value (the paper's) as a dotted level. Runs without MLE tails are left out.
render::PlotSpec alpha_umin_plot(const std::vector<BinCurve>& curves, char component, bool positive,
                                 double reference, const std::string& reference_label, int height);

// A scalar per point against a swept parameter (Kn against ν, α against e_n).
struct ScalarSeries {
  std::string label;
  std::vector<double> x, y, y_err;
};
render::PlotSpec scalar_plot(const std::vector<ScalarSeries>& series, const std::string& x_label,
                             const std::string& y_label, bool log_y, int height);

// The exponent of a tail of bin (1-based): alpha, err (NaN if the fit was refused).
void tail_exponent(const RunData& run, char component, bool positive, int bin, double& alpha,
                   double& err);

// "quickstart: ν = 0.56, e_n = 0.9, β_w = 0.9" from the summary.json next to run_h5 (the scene's
// name and its area fraction, e_n and beta_w); the directory's name if there is none.
std::string run_title(const std::filesystem::path& run_h5);

// Parses "1,5,9" into bins, each in 1..max; throws std::invalid_argument naming the bad item and
// the allowed range.
std::vector<int> parse_bins(const std::string& text, int max);

}  // namespace gpf
