#pragma once
// gpf figures: the panels of the paper's figures 1 to 4 drawn from a gpf sweep directory. Which
// figure a sweep reproduces is read from its index.json (the swept key) and the points' scenes
// (the fixed values: smooth or rough walls; figures/paper_figures.hpp); only finished points
// are drawn, each panel as a PNG, SVG or PDF with its data as CSV beside it, and
// DIR/figures/figures.json lists what was drawn from what (docs/plots.md).
#include <filesystem>

#include "render/plot/figure_file.hpp"

namespace gpf::figures {

struct FiguresRequest {
  std::filesystem::path dir;  // a `gpf sweep` output directory with index.json
  std::filesystem::path out;  // empty: dir/figures
  int width = 1600, height = 1200;
  render::FigureFormat format = render::FigureFormat::png;
  bool quiet = false;
};

// Draws them; gpf's exit status, with one error line for a failure.
int draw_sweep_figures(const FiguresRequest& request);

}  // namespace gpf::figures
