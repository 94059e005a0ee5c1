#pragma once
// How the bin-wise statistics are taken (stats/channel_statistics.hpp); the scene's [stats]
// section fills the fields it exposes, the others keep these defaults.
#include "common/vocabulary.hpp"

namespace gpf {

struct StatsConfig {
  int bins = 18;
  FluctuationMean mean = FluctuationMean::bin_instantaneous;
  int u_hist_bins = 81;  // histogram of u / sigma over [-u_hist_max, u_hist_max]
  double u_hist_max = 8;
  int cx_hist_bins = 100;
  double cx_min = 0, cx_max = 0;  // c_x histogram range; cx_max <= cx_min: fixed at first sample
  double pair_range = 20;         // R of g and C (clamped to L / 2)
  double pair_resolution = 0.1;   // dx bin width
  int pair_every = 0;             // g and C at every pair_every-th sample; 0: automatic
  int blocks = 20;                // minimum number of blocks for errors
  double tail_start = 2.5;        // |u| / sigma where the tail fits begin
  double tail_min_count = 10;     // the fit stops at the first bin with fewer counts
  int tail_min_points = 4;        // fewer usable bins: fit refused (NaN)
};

}  // namespace gpf
