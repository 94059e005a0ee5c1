#pragma once
// [waves]: what the density-wave field (stats/wave_field.hpp) samples and how often. The scene's
// keys fill this struct and the field reads it as it is; the channel's geometry and the bins come
// from the engine's and the statistics' own settings.
#include <cmath>
#include <cstddef>
#include <vector>

#include "common/vocabulary.hpp"

namespace gpf {

struct WaveSettings {
  bool enabled = false;
  double column_width = 1;  // requested; the field's dx = L / round(L / column_width)
  // 1-based inclusive bin ranges, besides band 0, which is always the whole width.
  std::vector<BinBand> bands;
  bool every_auto = true;  // every = "auto": from the flow at the start of sampling
  double every = 0;
  WaveFrame frame = WaveFrame::mean_flow;
  double max_megabytes = 256;  // bound on the stored rows, in MB of 1e6 bytes
  // Sampling at least this many transits of the box relative to the flow, L / |c - U| each, of
  // the whole width's travelling wave, beyond run.sample; 0: run.sample alone (the run protocol's,
  // src/run).
  double transits = 0;
  double transits_max_factor = 10;  // at most this times the time run.sample took

  std::size_t max_bytes() const {
    return static_cast<std::size_t>(std::llround(max_megabytes * 1e6));
  }
};

}  // namespace gpf
