#include "cli/figures_command.hpp"

#include <fmt/format.h>

#include <optional>
#include <stdexcept>

#include "cli/cli_error.hpp"
#include "cli/plot_command.hpp"
#include "figures/sweep_figures.hpp"
#include "render/plot/figure_file.hpp"

namespace gpf {

int figures_command(const FiguresOptions& o) {
  figures::FiguresRequest request;
  try {
    parse_size(o.size, request.width, request.height);
  } catch (const std::invalid_argument& e) {
    print_error(e.what());
    return kExitUsage;
  }
  const std::optional<render::FigureFormat> format = render::figure_format("figure." + o.format);
  if (!format) {
    print_error(fmt::format("--format '{}' is not one of png, svg, pdf", o.format));
    return kExitUsage;
  }
  request.format = *format;
  request.dir = o.dir;
  request.out = o.out;
  request.quiet = o.quiet;
  return figures::draw_sweep_figures(request);
}

}  // namespace gpf
