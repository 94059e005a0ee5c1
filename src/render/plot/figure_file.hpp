#pragma once
// Figure files: plot panels (plot.hpp) written as PNG, SVG or PDF, the format chosen by the
// file's extension, all drawn by cairo from the same layout (plot_draw.hpp), and beside each
// the plotted data as CSV (same stem, .csv), so that a figure can be redrawn with any other
// tool. Both files are written through a temporary name and a rename.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "render/frame/text.hpp"
#include "render/plot/plot.hpp"

namespace gpf::render {

enum class FigureFormat { png, svg, pdf };

// The format named by path's extension (".png", ".svg", ".pdf", any case); nullopt for any
// other extension or none.
std::optional<FigureFormat> figure_format(const std::filesystem::path& path);
// The extensions figure_format knows, for messages: ".png, .svg, .pdf".
inline constexpr char kFigureExtensions[] = ".png, .svg, .pdf";
// "png", "svg", "pdf".
const char* extension_of(FigureFormat format);

// Vector files (SVG, PDF) are 0.75 pt per pixel of the layout: 96 pixels to the inch.
inline constexpr double kPointsPerPixel = 0.75;

struct Figure {
  std::vector<PlotSpec> specs;
  std::vector<Viewport> panels;  // one per spec, in an image of width x height pixels
  int width = 0, height = 0;
  std::string source;  // what the data are, for the data file's first line ("gpf plot ...")
};

// The data file of a figure (docs/plots.md#data-files): three comment lines starting with '#'
// (the source, what a row holds, and what each panel's x and y are and in which unit, from the
// axis label: its bracketed end, "[√(d/g)]", or 1 where it has none), then a header row
// "panel,series,x,y,y_err" (",value" added when a panel has an image) and one row per point: the
// panel's number from 1, the series' label (or name; series with neither are left out), x (bin
// centres for a histogram), y, its error; image cells as rows "panel,<colour bar title>,x,y,,value"
// at the cells' centres. NaN is an empty field.
std::string plot_csv(const Figure& figure);

// The data file beside a figure file: the same path with the extension .csv.
std::filesystem::path data_path(const std::filesystem::path& figure);

// Writes the figure in the format of path's extension, and its data to data_path(path). Throws
// std::invalid_argument naming the extension and the allowed ones (nothing is written),
// FontError, std::runtime_error naming the file.
void write_figure(const std::filesystem::path& path, const Figure& figure,
                  const std::filesystem::path& font = kDefaultFontPath);

// The SVG or PDF document of a figure, as write_figure writes it (the page is width x height
// pixels at kPointsPerPixel). Throws std::invalid_argument for PNG, std::runtime_error if cairo
// reports an error.
std::string vector_figure(const Figure& figure, FigureFormat format,
                          const std::filesystem::path& font = kDefaultFontPath);

}  // namespace gpf::render
