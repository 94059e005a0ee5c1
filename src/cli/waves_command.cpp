#include "cli/waves_command.hpp"

#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "cli/cli_error.hpp"
#include "cli/run_command.hpp"
#include "h5md/h5md_reader.hpp"
#include "run/wave_output.hpp"

namespace gpf {
namespace {

std::string bands_text(const std::vector<WaveBandRecord>& bands) {
  std::string out;
  for (const WaveBandRecord& b : bands)
    out += fmt::format("{}{},{}", out.empty() ? "" : "; ", b.bin_lo, b.bin_hi);
  return out;
}

}  // namespace

int waves_command(const WavesOptions& o) {
  std::filesystem::path file = o.file;
  if (std::filesystem::is_directory(file)) file /= "run.h5";
  int want_lo = 0, want_hi = 0;
  if (!o.band.empty()) {
    char tail = 0;
    if (std::sscanf(o.band.c_str(), "%d,%d%c", &want_lo, &want_hi, &tail) != 2 || want_lo < 1 ||
        want_hi < want_lo) {
      print_error(
          fmt::format("--band {} is not a band of bins; allowed: LO,HI with 1 <= LO <= HI, "
                      "e.g. --band 8,11",
                      o.band));
      return kExitUsage;
    }
  }
  if (o.blocks < 2 || o.blocks > 1000) {
    print_error(fmt::format("--blocks {} is out of range; allowed: 2 <= blocks <= 1000", o.blocks));
    return kExitUsage;
  }
  if (!(o.lambda_min > 0) || !std::isfinite(o.lambda_min)) {
    print_error(
        fmt::format("--lambda-min {} is out of range; allowed: a length > 0 in d", o.lambda_min));
    return kExitUsage;
  }
  std::vector<WaveBandRecord> bands;
  try {
    bands = read_wave_field(H5mdReader(file));
  } catch (const std::exception& e) {
    print_error(e.what());
    return kExitFailure;
  }
  if (bands.empty()) {
    print_error(
        fmt::format("{}: has no density-wave field (/observables/waves); run the scene "
                    "with [waves] enabled = true",
                    file.string()));
    return kExitUsage;
  }
  if (!o.band.empty()) {
    std::erase_if(
        bands, [&](const WaveBandRecord& b) { return b.bin_lo != want_lo || b.bin_hi != want_hi; });
    if (bands.empty()) {
      print_error(fmt::format("{}: no band with bins {},{}; the file holds {}", file.string(),
                              want_lo, want_hi, bands_text(read_wave_field(H5mdReader(file)))));
      return kExitUsage;
    }
  }
  WaveAnalysisOptions options;
  options.blocks = o.blocks;
  options.lambda_min = o.lambda_min;
  nlohmann::ordered_json out = {{"bands", nlohmann::ordered_json::array()}};
  int status = kExitOk;
  for (const WaveBandRecord& band : bands) {
    try {
      const WaveAnalysis a = analyse_band(band, options);
      out["bands"].push_back(wave_json(a, band.bin_lo, band.bin_hi));
      if (!o.json)
        fmt::print(
            "bins {:>2}-{:<2}  S/S_noise max {:8.3g}  wavelength {:8.4g} d  phase speed {:8.4g} "
            "+- {:.2g}  mean flow {:8.4g} +- {:.2g}  power fraction {:.3f}  kinematic speed "
            "{:8.4g} +- {:.2g}  ({} rows of {} columns, {} blocks)\n",
            band.bin_lo, band.bin_hi, a.S_max_over_noise, a.wavelength, a.phase_speed,
            a.phase_speed_err, a.mean_flow, a.mean_flow_err, a.power_fraction, a.kinematic_speed,
            a.kinematic_speed_err, band.rows, band.columns, a.blocks);
    } catch (const std::invalid_argument& e) {
      print_error(
          fmt::format("{}: bins {}-{}: {}", file.string(), band.bin_lo, band.bin_hi, e.what()));
      status = kExitFailure;
    }
  }
  if (o.json) fmt::print("{}\n", out.dump(2));
  return status;
}

}  // namespace gpf
