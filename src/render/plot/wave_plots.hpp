#pragma once
// Pictures of density waves as plot specs (plot.hpp), from plain arrays: the space-time diagram
// nu(x, t) of a band in a chosen frame with the measured phase speed as a line, the static
// structure factor S(k)/S_noise against wavelength, and the space-time spectrum P(k, omega) in
// the lab frame with the lines omega = c k of the measured speeds. Definitions of the inputs:
// src/stats/wave_analysis.hpp; src/run/wave_pictures.* feeds them from run.h5.
#include <limits>
#include <string>
#include <vector>

#include "render/plot/plot.hpp"

namespace gpf::render {

// A band's area fraction field: column m covers x_f in [m dx, (m + 1) dx) of a frame moving at
// frame_velocity, lab x = x_f + frame_velocity (t - origin_time), periodic over columns dx.
struct WaveFieldArrays {
  int rows = 0, columns = 0;
  const double* nu = nullptr;  // [rows][columns]
  double dx = 1;
  double t0 = 0, dt = 1;  // time of row 0, and between rows
  double frame_velocity = 0, origin_time = 0;
};

// The field seen from a frame moving at velocity (x' = lab x - velocity (t - origin_time)), on
// the same columns: row r is the stored row shifted by (frame_velocity - velocity)(t_r -
// origin_time), periodically. A shift by a fraction of a column interpolates linearly between
// the two stored columns either side (periodic), which keeps the row's mean exactly and smooths
// a one-column feature by at most half a column.
std::vector<double> field_in_frame(const WaveFieldArrays& field, double velocity);
// The same in a frame that has moved by displacement[r] (d, lab) from origin_time at row r:
// a frame that follows a flow whose speed changes, where no one velocity would do.
std::vector<double> field_in_frame(const WaveFieldArrays& field,
                                   const std::vector<double>& displacement);

struct SpacetimeFigure {
  double velocity = 0;  // of the frame shown, lab (sqrt(g d))
  // When not empty: the frame shown has moved by displacement[r] (d) at row r (velocity is then
  // its mean, for the record), and the phase-speed line follows c (t - t_r) - displacement.
  std::vector<double> displacement;
  std::string frame_name;  // for the title: "lab frame", "mean-flow frame", "waves' frame"
  std::string x_label;     // "x", "x − U t", ... (units are added)
  // Lab-frame phase speed drawn as a dashed line of slope phase_speed - velocity; NaN: no line.
  double phase_speed = std::numeric_limits<double>::quiet_NaN();
  double phase_speed_err = std::numeric_limits<double>::quiet_NaN();
  std::string title;  // empty: "ν(x, t) in the <frame_name>"
  std::string time_unit = "\u221a(d/g)", velocity_unit = "\u221a(g d)";
};

// nu(x, t) with x across [0, L], time upwards, viridis over the 1st to 99th percentile of the
// values (at least 0.02 wide) with a colour bar, and the phase-speed line: one pass of it, centred
// on the picture, from the bottom edge to the top edge or to a side if it crosses the channel
// sooner (a line that wrapped many times would hide the waves it is there to compare with).
PlotSpec spacetime_plot(const WaveFieldArrays& field, const SpacetimeFigure& figure, int height);

// The line of spacetime_plot in data units (x, t), its two ends; empty without a phase speed.
struct PhaseLine {
  double x0 = 0, t0 = 0, x1 = 0, t1 = 0;
};
std::vector<PhaseLine> phase_speed_line(const WaveFieldArrays& field,
                                        const SpacetimeFigure& figure);

// S(k)/S_noise(k) against the wavelength 2 pi / k on log-log axes, markers joined by a thin line,
// the uncorrelated level 1 dashed, and the dominant mode (index into k; -1: none) marked.
PlotSpec structure_plot(const std::vector<double>& k, const std::vector<double>& S_over_noise,
                        int mode, const std::string& title, int height);

struct SpectrumFigure {
  std::vector<double> k;      // k_n (d^-1), equally spaced from k_1 = 2 pi / L
  std::vector<double> omega;  // frequencies in the frame of the columns, equally spaced, rising
  std::vector<double> power;  // [k][omega]
  double frame_velocity = 0;  // of the columns: omega_lab = omega + k frame_velocity
  // S(k)/S_noise(k) per k: where it is given, k is shown up to 1.5 times the largest k at which
  // it is at least 2 (but at least 8 k_1, at most all of k), since the waves live at small k and
  // the rest is noise; empty: all of k.
  std::vector<double> S_over_noise;
  double phase_speed = std::numeric_limits<double>::quiet_NaN();      // lab; NaN: no line
  double kinematic_speed = std::numeric_limits<double>::quiet_NaN();  // lab; NaN: no line
  std::string title;
  std::string frequency_unit = "\u221a(g/d)", velocity_unit = "\u221a(g d)";
};

// The spectrum in the lab frame as an image, k across and omega_lab up (the frequencies the
// shown k cover), log colour scale over the 3 decades below its largest value (at least down to
// the median, the noise floor), with
// the lines omega = c k of the phase speed and the kinematic speed in the legend. Each k column
// moves up by k frame_velocity, rounded to whole omega bins: the bins keep their values (no
// interpolation flattens a sharp peak), placed within half a bin of their true frequency.
PlotSpec spectrum_plot(const SpectrumFigure& figure, int height);

}  // namespace gpf::render
