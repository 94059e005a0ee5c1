#pragma once
// gpf sweep: every point of a scene's [sweep] into its own folder, several at a time, each as a
// child `gpf run` process (docs/scenes.md, "Sweeps").
#include <filesystem>
#include <string>
#include <vector>

namespace gpf {

struct SweepOptions {
  std::filesystem::path scene;
  std::filesystem::path out;           // empty: renders/<name>/
  std::vector<std::string> overrides;  // --set for every point
  int jobs = 0;                        // points at a time; 0 = the number of cores
  bool quiet = false;
};

int sweep_command(const SweepOptions& options);

}  // namespace gpf
