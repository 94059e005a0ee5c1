#pragma once
// gpf plot: one figure of one run (DIR/run.h5) as a PNG, SVG or PDF (by the extension of --out)
// with its data as CSV beside it: velocity distributions, profiles, g(x), C_xx(x) or the tails,
// in the paper's scalings, or the pictures of a run's density waves: space-time diagram, S(k)
// and P(k, omega) (docs/plots.md).
#include <filesystem>
#include <string>

namespace gpf {

struct PlotOptions {
  std::filesystem::path file;  // run.h5, or the run's directory
  std::string what;  // vdf | profiles | gx | cxx | tails | spacetime | structure | spectrum
  std::string bins = "1,5,9";       // 1-based, 1 and N at the walls
  int band = 0;                     // density-wave plots: the band of [waves] (0: whole width)
  std::string frame = "mean_flow";  // spacetime: lab | mean_flow | wave
  std::filesystem::path out;        // .png, .svg or .pdf; empty: <run dir>/plot-<what>.png
  std::string size = "1600x1200";
};

// The names --what accepts, "vdf, profiles, gx, cxx, tails, spacetime, structure, spectrum".
std::string plot_kinds();

// Parses "WxH" (16..16384 each); throws std::invalid_argument naming the flag and the format.
void parse_size(const std::string& text, int& width, int& height);

int plot_command(const PlotOptions& options);

}  // namespace gpf
