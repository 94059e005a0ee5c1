#include "cli/plot_command.hpp"

#include <fmt/format.h>

#include <array>
#include <exception>
#include <optional>
#include <stdexcept>
#include <vector>

#include "cli/cli_error.hpp"
#include "cli/run_command.hpp"
#include "figures/plot_panels.hpp"
#include "h5md/h5md_reader.hpp"
#include "render/plot/figure_file.hpp"
#include "run/wave_output.hpp"
#include "run/wave_pictures.hpp"

namespace gpf {

namespace {
constexpr std::array<const char*, 8> kKinds = {"vdf",   "profiles",  "gx",        "cxx",
                                               "tails", "spacetime", "structure", "spectrum"};

bool is_wave_kind(const std::string& what) {
  return what == "spacetime" || what == "structure" || what == "spectrum";
}

// The lines gpf plot prints for what it wrote: the figure, then its data.
void print_written(const std::filesystem::path& out) {
  fmt::print("{}\n{}\n", out.string(), render::data_path(out).string());
}

// "gpf plot --what vdf --bins 1,5,9 of runs/x/run.h5", for the data file.
std::string source_line(const PlotOptions& o, const std::filesystem::path& file, bool bins) {
  return fmt::format("gpf plot --what {}{} of {}", o.what, bins ? " --bins " + o.bins : "",
                     file.string());
}

// The density-wave pictures, from /observables/waves of the run: the band's field for the
// space-time diagram, its stored analysis for all three. A run without the field is refused
// with status 2, as gpf waves refuses it: the scene was not asked for it.
int wave_plot(const PlotOptions& o, const std::filesystem::path& file,
              const std::filesystem::path& out, int width, int height) {
  SpacetimeFrame frame = SpacetimeFrame::mean_flow;
  try {
    frame = parse_spacetime_frame(o.frame);
  } catch (const std::invalid_argument& e) {
    print_error(fmt::format("--frame: {}", e.what()));
    return kExitUsage;
  }
  std::vector<WaveBandRecord> bands;
  std::optional<WaveAnalysis> analysis;
  render::PlotSpec spec;
  try {
    const H5mdReader reader(file);
    bands = read_wave_field(reader);
    if (bands.empty()) {
      print_error(fmt::format(
          "{}: holds no density-wave field (/observables/waves); run the scene with [waves] "
          "enabled = true",
          file.string()));
      return kExitUsage;
    }
    if (o.band < 0 || static_cast<std::size_t>(o.band) >= bands.size()) {
      print_error(
          fmt::format("--band {}: the run has bands 0..{} (0: the whole width, then "
                      "waves.bands) ({})",
                      o.band, bands.size() - 1, file.string()));
      return kExitUsage;
    }
    const WaveBandRecord& band = bands[static_cast<std::size_t>(o.band)];
    analysis = read_wave_analysis(reader, static_cast<std::size_t>(o.band));
    if (!analysis && o.what != "spacetime")
      throw std::runtime_error(fmt::format(
          "{}: band {} ({}) was not analysed (too few samples of the field); no {} to draw",
          file.string(), o.band, band_name(band), o.what == "structure" ? "S(k)" : "P(k, \u03c9)"));
    std::string prefix = run_title(file);
    prefix = prefix.substr(0, prefix.find(':'));  // the run's name: the band says the rest
    if (o.what == "spacetime")
      spec = wave_spacetime_spec(band, analysis ? &*analysis : nullptr, frame, prefix, height);
    else if (o.what == "structure")
      spec = wave_structure_spec(band, *analysis, prefix, height);
    else
      spec = wave_spectrum_spec(band, *analysis, prefix, height);
    render::write_figure(
        out, {{spec},
              {{0, 0, width, height}},
              width,
              height,
              source_line(o, file, false) + fmt::format(", band {}, frame {}", o.band, o.frame)});
  } catch (const std::exception& e) {
    print_error(e.what());
    return kExitFailure;
  }
  print_written(out);
  return kExitOk;
}
}  // namespace

std::string plot_kinds() {
  std::string s;
  for (const char* k : kKinds) s += (s.empty() ? "" : ", ") + std::string(k);
  return s;
}

void parse_size(const std::string& text, int& width, int& height) {
  const auto x = text.find('x');
  const auto number = [](const std::string& s, int& v) {
    std::size_t used = 0;
    try {
      v = std::stoi(s, &used);
    } catch (const std::exception&) {
      return false;
    }
    return used == s.size() && v >= 16 && v <= 16384;
  };
  if (x == std::string::npos || !number(text.substr(0, x), width) ||
      !number(text.substr(x + 1), height))
    throw std::invalid_argument("--size: '" + text +
                                "' is not WIDTHxHEIGHT with both in 16..16384 (e.g. 1600x1200)");
}

int plot_command(const PlotOptions& o) {
  // Everything is checked and drawn before the one write at the end: a bad option, a missing
  // or foreign file or a bin out of range leaves nothing behind.
  bool known = false;
  for (const char* k : kKinds) known = known || o.what == k;
  if (!known) {
    print_error(fmt::format("--what '{}' is not one of {}", o.what, plot_kinds()));
    return kExitUsage;
  }
  int width = 0, height = 0;
  try {
    parse_size(o.size, width, height);
  } catch (const std::invalid_argument& e) {
    print_error(e.what());
    return kExitUsage;
  }
  if (!o.out.empty() && !render::figure_format(o.out)) {
    const std::string ext = o.out.extension().string();
    print_error(fmt::format("--out {}: {}; allowed: {}", o.out.string(),
                            ext.empty() ? "no extension" : "unknown extension '" + ext + "'",
                            render::kFigureExtensions));
    return kExitUsage;
  }
  std::filesystem::path file = o.file;
  if (std::filesystem::is_directory(file)) file /= "run.h5";
  if (is_wave_kind(o.what))
    return wave_plot(
        o, file, o.out.empty() ? file.parent_path() / fmt::format("plot-{}.png", o.what) : o.out,
        width, height);
  RunData run;
  try {
    run = load_run(file);
  } catch (const std::exception& e) {
    print_error(e.what());
    return kExitFailure;
  }
  std::vector<int> bins;
  try {
    // Profiles span every bin: --bins (whose default 1,5,9 a run of fewer bins lacks) is not
    // theirs to check.
    if (o.what != "profiles") bins = parse_bins(o.bins, run.bins);
  } catch (const std::invalid_argument& e) {
    print_error(fmt::format("{} ({})", e.what(), file.string()));
    return kExitUsage;
  }
  const std::filesystem::path out =
      o.out.empty() ? file.parent_path() / ("plot-" + o.what + ".png") : o.out;

  std::vector<BinCurve> curves;
  for (int b : bins) curves.push_back({&run, b, fmt::format("bin {}", b)});
  std::vector<render::PlotSpec> specs;
  std::vector<render::Viewport> panels;
  const bool wide = width >= height;
  if (o.what == "vdf" || o.what == "tails") {
    // Two panels, u_x and u_y, side by side (or stacked in a tall image).
    panels =
        wide ? render::grid_panels(width, height, 1, 2) : render::grid_panels(width, height, 2, 1);
    const int h = panels[0].height;
    for (char c : {'x', 'y'})
      specs.push_back(o.what == "vdf" ? vdf_plot(curves, c, false, h) : tails_plot(curves, c, h));
  } else if (o.what == "profiles") {
    panels =
        wide ? render::grid_panels(width, height, 1, 3) : render::grid_panels(width, height, 3, 1);
    const std::vector<Labelled> runs{{&run, ""}};
    for (const char* f : {"Ux", "T", "nu"})
      specs.push_back(profile_plot(runs, f, std::min(panels[0].height, panels[0].width * 4 / 3)));
  } else {
    panels = {{0, 0, width, height}};
    specs.push_back(correlation_plot(curves, o.what == "gx" ? "g" : "cxx", height));
  }
  const std::string title = run_title(file);
  for (render::PlotSpec& s : specs) s.title = title;

  try {
    const bool bins_used = o.what != "profiles";
    render::write_figure(out, {specs, panels, width, height, source_line(o, file, bins_used)});
  } catch (const std::exception& e) {
    print_error(e.what());
    return kExitFailure;
  }
  print_written(out);
  return kExitOk;
}

}  // namespace gpf
