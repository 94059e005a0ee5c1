#pragma once
// How the bin-wise statistics are taken (stats/channel_statistics.hpp); the scene's [stats]
// section fills the fields it exposes, the others keep these defaults.
#include "common/vocabulary.hpp"

namespace gpf {

struct StatsConfig {
  int bins = 18;
  FluctuationMean mean = FluctuationMean::bin_instantaneous;
  // Fine uniform histogram of u / sigma over [-u_hist_max, u_hist_max]: 0.1 sigma bins, with an
  // edge at u = 0 so that each tail's counts start there. The stored densities merge them into
  // bins that widen beyond vdf_fine_until by vdf_growth per bin (stats/tail_fit.hpp).
  int u_hist_bins = 300;
  double u_hist_max = 15;
  double vdf_fine_until = 3;
  double vdf_growth = 1.12;
  int cx_hist_bins = 100;
  double cx_min = 0, cx_max = 0;  // c_x histogram range; cx_max <= cx_min: fixed at first sample
  double pair_range = 20;         // R of g and C (clamped to L / 2)
  double pair_resolution = 0.1;   // dx bin width
  int pair_every = 0;             // g and C at every pair_every-th sample; 0: automatic
  int blocks = 20;                // minimum number of blocks for errors
  double tail_start = 2.5;        // |u| / sigma where the tail fits begin
  double tail_fit_width = 0.2;    // bins of the least-squares tail fit: fine bins merged
  double tail_min_count = 10;     // the fit stops at the first bin with fewer counts
  int tail_min_points = 4;        // fewer usable bins: fit refused (NaN)
  int tail_bootstrap = 200;       // resamples for the error of the MLE exponent (0: none)
};

}  // namespace gpf
