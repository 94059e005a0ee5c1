#pragma once
// The paper's figures as a table: each entry recognises the sweep it is drawn from (which key
// is swept, what the walls and the dissipation are) and has one function that draws its panels
// from the finished points. gpf figures looks the sweep up here (docs/plots.md).
#include <cstddef>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "figures/plot_panels.hpp"
#include "render/plot/figure_file.hpp"

namespace gpf::figures {

// One point of the sweep as the figures see it: a finished run, or with replicas the mean of
// its replica group (combined.h5).
struct FigurePoint {
  std::string folder;
  nlohmann::json parameters;
  double value = 0;   // the swept value (first key); NaN if it is not a number
  std::string label;  // "ν = 0.3"
  std::unique_ptr<RunData> run;
};

// Writes each panel as <stem>.<format> with <stem>.csv beside it, and keeps the list of them
// for figures.json.
class PanelWriter {
 public:
  PanelWriter(std::filesystem::path out, int width, int height, render::FigureFormat format,
              std::string source, bool quiet);
  // bins: the paper's bins the panel shows; points: how many points it draws.
  void draw(const std::string& stem, const std::string& panel, const std::string& what,
            render::PlotSpec spec, const std::vector<int>& bins, std::size_t points);
  const nlohmann::json& index() const { return index_; }

 private:
  std::filesystem::path out_;
  int width_, height_;
  render::FigureFormat format_;
  std::string source_;
  bool quiet_;
  nlohmann::json index_ = nlohmann::json::array();
};

// What a figure's function draws from, and the panels all figures share.
struct FigureContext {
  const std::vector<FigurePoint>& points;
  std::string fixed_text;  // "β_w = 0.9, e_n = 0.99": the fixed values, added to each title
  PanelWriter& panels;
  int height;  // of a panel, pixels: the plots size their type by it

  // Bin k of the paper for every point, labelled by the point.
  std::vector<BinCurve> curves_in_bin(int k) const;
  std::vector<Labelled> all_runs() const;
  render::PlotSpec titled(render::PlotSpec spec, const std::string& title) const;
  // P(u_c)/P(0) of every point, one panel per bin; log_x: log-log over u > 0.
  void vdf_panels(const std::string& prefix, const std::string& panel, char c, bool log_x,
                  const std::vector<int>& bins) const;
  // U_x, T and nu across the channel of every point.
  void profile_panels(const std::string& prefix, const std::string& panel) const;
};

// What a sweep is, as far as recognising its figure goes. beta_w, e_n: the fixed wall roughness
// and restitution (NaN if unknown or swept).
struct SweepKind {
  std::vector<std::string> keys;  // the swept keys
  double beta_w, e_n;
};

struct PaperFigure {
  std::string_view name;  // "fig1", as figures.json names it
  std::string_view what;  // the sweep it is drawn from
  bool (*recognises)(const SweepKind&);
  void (*draw)(const FigureContext&);
};

// fig1 (area fraction, smooth walls, quasi-elastic), alpha-density (area fraction, smooth
// walls, e_n < 0.95), fig2-3 (e_n), fig4-density (area fraction, rough walls), fig4-roughness
// (beta_w), and last generic, which recognises every sweep: velocity distributions and
// profiles. At most one of the others recognises a sweep.
std::span<const PaperFigure> paper_figures();
// The entry of that name; nullptr for a name the table does not have.
const PaperFigure* find_figure(std::string_view name);
// The first entry that recognises the sweep (generic if no other does).
const PaperFigure& recognise_figure(const SweepKind& kind);

// A parameter's value as a label writes it: "0.3", "auto".
std::string value_text(const nlohmann::json& v);

// Bin k of the paper's 18 in a run of n bins (the same place across the channel).
int paper_bin(int k, int n);

}  // namespace gpf::figures
