#pragma once
// gpf figures: the panels of the paper's figures 1 to 4 drawn from a gpf sweep directory. Which
// figure a sweep reproduces is read from its index.json (the swept key) and the points' scenes
// (the fixed values: smooth or rough walls); only finished points are drawn, each panel as a
// PNG, SVG or PDF with its data as CSV beside it, and DIR/figures/figures.json lists what was
// drawn from what (docs/plots.md).
#include <filesystem>
#include <string>
#include <vector>

namespace gpf {

struct FiguresOptions {
  std::filesystem::path dir;  // a `gpf sweep` output directory with index.json
  std::filesystem::path out;  // empty: dir/figures
  std::string size = "1600x1200";
  std::string format = "png";  // png | svg | pdf: the panels' files (each with its .csv)
  bool quiet = false;
};

// The figure a sweep reproduces: "fig1" (area fraction, smooth walls, quasi-elastic),
// "alpha-density" (area fraction, smooth walls, e_n < 0.95), "fig2-3" (e_n), "fig4-density"
// (area fraction, rough walls), "fig4-roughness" (beta_w), or "generic". keys: the swept keys;
// beta_w, e_n: the fixed wall roughness and restitution (NaN if unknown or swept).
std::string detect_figure(const std::vector<std::string>& keys, double beta_w, double e_n);

int figures_command(const FiguresOptions& options);

}  // namespace gpf
