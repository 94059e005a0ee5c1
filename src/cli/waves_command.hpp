#pragma once
// gpf waves: the density-wave analysis of a run's stored field (run.h5 of a run with [waves]),
// per band: structure factor, dominant travelling mode, phase speed, mean flow and
// kinematic-wave speed (docs/density-waves.md).
#include <filesystem>
#include <string>

namespace gpf {

struct WavesOptions {
  std::filesystem::path file;  // run.h5, or the run's directory
  bool json = false;           // {"bands": [...]} on stdout
  std::string band;            // "lo,hi": only the stored band with these bins
  int blocks = 8;              // independent time blocks for the errors
  double lambda_min = 5;       // shortest wavelength considered (d)
};

int waves_command(const WavesOptions& options);

}  // namespace gpf
