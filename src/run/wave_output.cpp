#include "run/wave_output.hpp"

#include "common/units.hpp"

#include <fmt/format.h>

#include <stdexcept>

namespace gpf {

WaveFieldConfig wave_field_config(const Scene& scene) {
  WaveFieldConfig c;
  c.length = scene.engine.length;
  c.width = scene.engine.width;
  c.periodic_y = scene.engine.boundary_y == BoundaryY::periodic;
  c.bins = scene.stats.bins;
  c.settings = scene.waves;
  return c;
}

WaveFieldConfig wave_field_config(const Scene& scene, const WaveClock& clock, double origin_time) {
  WaveFieldConfig c = wave_field_config(scene);
  c.every = clock.every;
  c.frame_velocity = clock.frame_velocity;
  c.origin_time = origin_time;
  return c;
}

WaveClock wave_clock(const Scene& scene, const Snapshot& start, double fallback) {
  const WaveSettings& ws = scene.waves;
  double sum = 0;
  for (double v : start.vx) sum += v;
  WaveClock clock;
  clock.frame_velocity = ws.frame == WaveFrame::mean_flow ? sum / double(start.vx.size()) : 0.0;
  if (!ws.every_auto) {
    clock.every = ws.every;
    return clock;
  }
  const double dx =
      scene.engine.length / WaveField::column_count(scene.engine.length, ws.column_width);
  const double automatic = wave_sampling_interval(start.y, start.vx, start.width, scene.stats.bins,
                                                  ws.bands, dx, clock.frame_velocity);
  clock.every = automatic > 0 ? automatic : fallback;
  return clock;
}
namespace {

std::string band_path(std::size_t b) {
  return fmt::format("waves/band_{}", b);
}

template <class T>
T attribute(const std::map<std::string, H5mdAttributeValue>& a, const std::string& group,
            const char* name) {
  const auto it = a.find(name);
  if (it == a.end())
    throw std::runtime_error(fmt::format("/observables/{} has no attribute {}", group, name));
  if (const auto* v = std::get_if<T>(&it->second)) return *v;
  if constexpr (std::is_same_v<T, double>)
    if (const auto* i = std::get_if<std::int64_t>(&it->second)) return double(*i);
  throw std::runtime_error(
      fmt::format("/observables/{}: attribute {} has the wrong type", group, name));
}

}  // namespace

WaveFieldView WaveBandRecord::view() const {
  WaveFieldView v;
  v.rows = int(rows);
  v.columns = int(columns);
  v.dt = sample_every;
  v.dx = dx;
  v.band_height = band_height;
  v.frame_velocity = frame_velocity;
  v.nu = nu.data();
  v.j = j.data();
  return v;
}

std::vector<WaveBandRecord> wave_bands(const WaveField& field, const WaveSampling& sampling) {
  std::vector<WaveBandRecord> out;
  for (int b = 0; b < field.bands(); ++b) {
    WaveBandRecord r;
    std::tie(r.bin_lo, r.bin_hi) = field.band_bins(b);
    r.step = field.sample_indices();
    r.time = field.times();
    r.nu = field.nu(b);
    r.j = field.j(b);
    r.rows = field.rows();
    r.columns = std::size_t(field.columns());
    r.dx = field.dx();
    r.band_height = field.band_height(b);
    r.sample_every = sampling.every;
    r.sample_every_automatic = sampling.automatic;
    r.frame_velocity = field.config().frame_velocity;
    r.origin_time = field.config().origin_time;
    r.rows_dropped = std::int64_t(field.rows_dropped());
    out.push_back(std::move(r));
  }
  return out;
}

void write_wave_field(H5mdWriter& w, const std::vector<WaveBandRecord>& bands) {
  for (std::size_t b = 0; b < bands.size(); ++b) {
    const WaveBandRecord& r = bands[b];
    const std::string group = band_path(b);
    w.write_field(group + "/nu", r.step, r.time, r.nu, r.columns, "1",
                  "area fraction in each column: the band's disks' area in the column (each disk "
                  "split exactly by circle segments) over the column's area");
    w.write_field(group + "/j", r.step, r.time, r.j, r.columns, unit::velocity,
                  "flux nu u_x in each column, lab-frame u_x, with the same area shares");
    w.write_attributes(
        group, {{"bins", std::pair(r.bin_lo, r.bin_hi)},
                {"dx", r.dx},
                {"band_height", r.band_height},
                {"sample_every", r.sample_every},
                {"sample_every_automatic", r.sample_every_automatic ? 1 : 0},
                {"frame_velocity", r.frame_velocity},
                {"origin_time", r.origin_time},
                {"rows_dropped", r.rows_dropped},
                {"columns_frame",
                 "column m covers x - frame_velocity (t - origin_time) in [m dx, (m + 1) dx), "
                 "wrapped into [0, L)"}});
  }
}

std::vector<WaveBandRecord> read_wave_field(const H5mdReader& reader) {
  std::vector<WaveBandRecord> out;
  const std::vector<std::string> fields = reader.fields();
  for (std::size_t b = 0;; ++b) {
    const std::string group = band_path(b);
    if (std::find(fields.begin(), fields.end(), group + "/nu") == fields.end()) break;
    WaveBandRecord r;
    TimeField nu = reader.read_field(group + "/nu");
    TimeField j = reader.read_field(group + "/j");
    if (nu.rows != j.rows || nu.columns != j.columns)
      throw std::runtime_error(fmt::format("/observables/{}: nu and j differ in shape", group));
    const auto a = reader.read_attributes(group);
    std::tie(r.bin_lo, r.bin_hi) = attribute<std::pair<int, int>>(a, group, "bins");
    r.dx = attribute<double>(a, group, "dx");
    r.band_height = attribute<double>(a, group, "band_height");
    r.sample_every = attribute<double>(a, group, "sample_every");
    r.sample_every_automatic = attribute<std::int64_t>(a, group, "sample_every_automatic") != 0;
    r.frame_velocity = attribute<double>(a, group, "frame_velocity");
    r.origin_time = attribute<double>(a, group, "origin_time");
    r.rows_dropped = attribute<std::int64_t>(a, group, "rows_dropped");
    r.rows = nu.rows;
    r.columns = nu.columns;
    r.step = std::move(nu.step);
    r.time = std::move(nu.time);
    r.nu = std::move(nu.value);
    r.j = std::move(j.value);
    out.push_back(std::move(r));
  }
  return out;
}

WaveAnalysis analyse_band(const WaveBandRecord& band, const WaveAnalysisOptions& options) {
  return analyse_waves(band.view(), options);
}

}  // namespace gpf
