#pragma once
// The density-wave field in run.h5 (/observables/waves/band_<b>/{nu,j} with the band's
// attributes; docs/file-format.md#density-waves) and its analysis per band, shared by `gpf run`
// (at the end of a run with [waves]) and `gpf waves` (on any such run.h5).
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "h5md/h5md_file.hpp"
#include "h5md/h5md_reader.hpp"
#include "scene/scene.hpp"
#include "stats/wave_analysis.hpp"
#include "stats/wave_field.hpp"

namespace gpf {

// One band's field as stored: [rows][columns] of nu and j, their times, and how they were taken.
struct WaveBandRecord {
  int bin_lo = 1, bin_hi = 1;
  std::vector<std::int64_t> step;
  std::vector<double> time, nu, j;
  std::size_t rows = 0, columns = 0;
  double dx = 0, band_height = 0, sample_every = 0, frame_velocity = 0, origin_time = 0;
  bool sample_every_automatic = false;
  std::int64_t rows_dropped = 0;
  WaveFieldView view() const;
};

// How the field's sampling interval was chosen, for the file.
struct WaveSampling {
  double every = 0;
  bool automatic = false;
};

// The field a scene's [waves] asks for: its geometry, columns, bands (the whole width first, then
// the listed ones) and size bound. Callers set when and in which frame it is sampled.
WaveFieldConfig wave_field_config(const Scene& scene);

// The field's frame and sampling interval, fixed from the flow at the start of sampling: the
// frame moves at the mean c_x (frame = "mean_flow") or stands (frame = "lab"); the interval is
// [waves] every, or else wave_sampling_interval's (`fallback` when the flow gives none).
struct WaveClock {
  double every = 0, frame_velocity = 0;
};
WaveClock wave_clock(const Scene& scene, const Snapshot& start, double fallback);
// The scene's field on that clock, its samples counted from origin_time.
WaveFieldConfig wave_field_config(const Scene& scene, const WaveClock& clock, double origin_time);

std::vector<WaveBandRecord> wave_bands(const WaveField& field, const WaveSampling& sampling);

// Writes every band under /observables/waves/band_<b>.
void write_wave_field(H5mdWriter& w, const std::vector<WaveBandRecord>& bands);
// Reads them back; an empty list if the file has no density-wave field.
std::vector<WaveBandRecord> read_wave_field(const H5mdReader& r);

// The analysis of one band; a band too short to analyse gives std::invalid_argument from
// analyse_waves, which callers report.
WaveAnalysis analyse_band(const WaveBandRecord& band, const WaveAnalysisOptions& options = {});

}  // namespace gpf
