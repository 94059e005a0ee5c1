#pragma once
// gpf figures on the command line: the options read, then the figures library
// (src/figures/sweep_figures.hpp) draws the paper's panels from a gpf sweep directory.
#include <filesystem>
#include <string>

namespace gpf {

struct FiguresOptions {
  std::filesystem::path dir;  // a `gpf sweep` output directory with index.json
  std::filesystem::path out;  // empty: dir/figures
  std::string size = "1600x1200";
  std::string format = "png";  // png | svg | pdf: the panels' files (each with its .csv)
  bool quiet = false;
};

int figures_command(const FiguresOptions& options);

}  // namespace gpf
