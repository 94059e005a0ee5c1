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

std::string pm(double value, double err) {
  return fmt::format("{:.5g} +- {:.2g}", value, err);
}

// One band as text: the class and why, the numbers with units and counts, the phase speed only
// for travelling waves.
void print_band(const WaveBandRecord& band, const WaveAnalysis& a) {
  fmt::print("bins {}-{}: {}{} ({})\n", band.bin_lo, band.bin_hi, wave_class_name(a.wave_class),
             a.slugs ? " + slugs" : "", a.class_reason);
  fmt::print(
      "  from {} of {} stored rows ({} blocks of {}, {} dropped before), {} columns of {:.4g} d\n",
      a.blocks * a.block_rows, band.rows, a.blocks, a.block_rows, band.rows_dropped, band.columns,
      a.dx);
  fmt::print(
      "  S_max/S_noise {:.4g} (at {:.4g} d); dominant wavelength {:.4g} d; coherence {:.3f} "
      "(smallest at a lag of {:.3g} tau); phase step {:.3g} rad per sample\n",
      a.S_max_over_noise, a.S_max_wavelength, a.wavelength, a.coherence, a.coherence_lag * a.dt,
      a.phase_step);
  if (a.wave_class == WaveClass::travelling)
    fmt::print("  phase speed c {} d/tau (lab)\n", pm(a.phase_speed, a.phase_speed_err));
  else
    fmt::print("  no phase speed: not travelling waves ({})\n", a.class_reason);
  fmt::print("  mean flow {} d/tau; kinematic speed dj/dnu {} d/tau; power fraction {:.3f}\n",
             pm(a.mean_flow, a.mean_flow_err), pm(a.kinematic_speed, a.kinematic_speed_err),
             a.power_fraction);
  fmt::print("  slugs: {} ({})\n", a.slugs ? "yes" : "no", a.slugs_reason);
  fmt::print("  slug cores ({} cells, nu >= 0.6): nu {}, j {} d/tau, core velocity {} d/tau\n",
             a.core_cells, pm(a.slug_nu.value, a.slug_nu.err), pm(a.slug_j.value, a.slug_j.err),
             pm(a.core_velocity.value, a.core_velocity.err));
  fmt::print("  gas ({} cells, nu < 0.3): nu {}, j {} d/tau; shock speed {} d/tau\n", a.gas_cells,
             pm(a.gas_nu.value, a.gas_nu.err), pm(a.gas_j.value, a.gas_j.err),
             pm(a.shock_speed.value, a.shock_speed.err));
  if (a.slug_nature != SlugNature::undetermined)
    fmt::print("  slugs are a {}: c explained by core velocity {}, shock speed {}, c_kin {}\n",
               slug_nature_name(a.slug_nature), a.core_explains ? "yes" : "no",
               a.shock_explains ? "yes" : "no", a.kinematic_explains ? "yes" : "no");
  else
    fmt::print("  what the slugs are: undetermined ({})\n", a.slug_nature_reason);
  fmt::print(
      "  growth ({} windows of {} rows): fastest {} tau^-1 at wavelength {:.4g} d; slugs "
      "per length {:.3g} -> {:.3g} d^-1 (first -> last window)\n",
      a.growth_windows, a.window_rows, pm(a.fastest_growth_rate, a.fastest_growth_rate_err),
      a.fastest_growth_wavelength, a.slugs_per_length.empty() ? NAN : a.slugs_per_length.front(),
      a.slugs_per_length.empty() ? NAN : a.slugs_per_length.back());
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
      nlohmann::ordered_json report = wave_report_json(a, band.bin_lo, band.bin_hi);
      report["counts"]["rows_dropped"] = band.rows_dropped;
      out["bands"].push_back(std::move(report));
      if (!o.json) print_band(band, a);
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
