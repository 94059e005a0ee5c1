#include "figures/paper_figures.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>

namespace gpf::figures {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A number with a real minus sign, as on the axes.
std::string signed_text(double v, int decimals) {
  const std::string s = fmt::format("{:.{}f}", std::fabs(v), decimals);
  return v < 0 && s.find_first_not_of("0.") != std::string::npos ? "\u2212" + s : s;
}

bool one_key(const SweepKind& k, std::string_view key) {
  return k.keys.size() == 1 && k.keys[0] == key;
}

// The paper's smooth walls are beta_w = 0.9, its rough ones 0.1; its density series are
// quasi-elastic (e_n = 0.99), a dissipative one is the tails' density dependence.
bool smooth_walls(const SweepKind& k) {
  return std::isfinite(k.beta_w) && k.beta_w >= 0.5;
}
bool dissipative(const SweepKind& k) {
  return std::isfinite(k.e_n) && k.e_n < 0.95;
}

// ---- figure 1: the area-fraction sweep with smooth walls ----------------------------------

bool is_fig1(const SweepKind& k) {
  return one_key(k, "system.area_fraction") && smooth_walls(k) && !dissipative(k);
}

void draw_fig1(const FigureContext& f) {
  f.vdf_panels("fig1a", "1a", 'x', false, {1, 5, 9});
  f.vdf_panels("fig1a", "1a", 'y', false, {1, 5, 9});
  // Kn of the centre bins (9, 10): measured, from the collision rate and mean speed there,
  // and Enskog's formula at their measured nu; runs without bin-wise Kn give the channel's.
  ScalarSeries measured{"measured, bins 9-10", {}, {}, {}};
  ScalarSeries enskog{"Enskog's l_f at the measured \u03bd", {}, {}, {}};
  for (const FigurePoint& p : f.points) {
    const RunData& r = *p.run;
    const auto centre = [&](const std::vector<double>& v) {
      return (v[static_cast<std::size_t>(paper_bin(9, r.bins) - 1)] +
              v[static_cast<std::size_t>(paper_bin(10, r.bins) - 1)]) /
             2;
    };
    measured.x.push_back(p.value);
    enskog.x.push_back(p.value);
    enskog.y_err.push_back(kNaN);
    if (r.Kn_bins.empty()) {
      measured.y.push_back(kNaN);
      measured.y_err.push_back(kNaN);
      enskog.y.push_back(r.Kn);
    } else {
      measured.y.push_back(centre(r.Kn_bins));
      measured.y_err.push_back(centre(r.Kn_bins_err));
      enskog.y.push_back(centre(r.Kn_enskog));
    }
  }
  f.panels.draw(
      "fig1a-Kn", "1a, left inset",
      "Knudsen number of the centre bins against the area fraction: measured and Enskog's",
      f.titled(scalar_plot({measured, enskog}, "\u03bd", "Kn", true, f.height), "Kn"), {9, 10},
      f.points.size());
  f.profile_panels("fig1b", "1b");
}

// ---- figures 2 and 3: the dissipation sweep -----------------------------------------------

bool is_fig2_3(const SweepKind& k) {
  return one_key(k, "collisions.e_n");
}

// α at the centre: the tails of bins 9 and 10 (mirror images), both signs, weighted by their
// errors; beside each, the α the same fits give for a Gaussian (their mean).
void draw_fig2a_alpha(const FigureContext& f) {
  std::vector<ScalarSeries> alpha;
  double range_lo = kNaN, range_hi = kNaN;  // of the fits used, |u|/σ
  for (char c : {'x', 'y'}) {
    ScalarSeries s{fmt::format("\u03b1_{}", c), {}, {}, {}};
    ScalarSeries gs{fmt::format("\u03b1_{} of a Gaussian, same fit ranges", c), {}, {}, {}};
    for (const FigurePoint& p : f.points) {
      double sw = 0, swa = 0, sg = 0;
      int ng = 0;
      for (int k : {9, 10})
        for (bool positive : {true, false}) {
          const int bin = paper_bin(k, p.run->bins);
          double a = 0, e = 0;
          tail_exponent(*p.run, c, positive, bin, a, e);
          if (!(std::isfinite(a) && e > 0)) continue;
          sw += 1 / (e * e), swa += a / (e * e);
          const RunData::Tail& t = run_tail(*p.run, c, positive);
          const auto b = static_cast<std::size_t>(bin - 1);
          sg += t.alpha_gaussian[b], ++ng;
          range_lo = std::isnan(range_lo) ? t.range[2 * b] : std::min(range_lo, t.range[2 * b]);
          range_hi =
              std::isnan(range_hi) ? t.range[2 * b + 1] : std::max(range_hi, t.range[2 * b + 1]);
        }
      s.x.push_back(p.value);
      s.y.push_back(sw > 0 ? swa / sw : kNaN);
      s.y_err.push_back(sw > 0 ? 1 / std::sqrt(sw) : kNaN);
      gs.x.push_back(p.value);
      gs.y.push_back(ng > 0 ? sg / ng : kNaN);
    }
    alpha.push_back(std::move(s));
    alpha.push_back(std::move(gs));
  }
  const std::string range_text =
      std::isfinite(range_lo)
          ? fmt::format("least squares on log-log over |u|/\u03c3 in [{:.1f}, {:.1f}]", range_lo,
                        range_hi)
          : std::string("no tail fit succeeded");
  render::PlotSpec alpha_spec = scalar_plot(alpha, "e_n", "\u03b1", false, f.height);
  // The Gaussian references: dashed, in the colour of their exponent, no markers.
  for (std::size_t k = 1; k < alpha_spec.series.size(); k += 2) {
    render::Series& g = alpha_spec.series[k];
    g.colour = alpha_spec.series[k - 1].colour;
    g.line = render::LineStyle::dashed;
    g.marker = render::Marker::none;
  }
  f.panels.draw("fig2a-alpha", "2a, left inset",
                "tail exponents alpha_x, alpha_y at the centre (bins 9, 10, both tails) against "
                "e_n, with the alpha of a Gaussian over the same ranges; " +
                    range_text,
                f.titled(std::move(alpha_spec), "power-law exponents (" + range_text + ")"),
                {9, 10}, f.points.size());
}

void draw_fig2a(const FigureContext& f) {
  const std::size_t n = f.points.size();
  f.vdf_panels("fig2a", "2a", 'x', false, {9, 1});
  // Bin 5: the skewness of each point in the legend.
  std::vector<BinCurve> c5 = f.curves_in_bin(5);
  for (BinCurve& c : c5)
    c.label += ", skew " + signed_text(c.run->skew_ux[static_cast<std::size_t>(c.bin - 1)], 2);
  f.panels.draw("fig2a-ux-bin5", "2a, lower inset", "P(u_x)/P(0) in bin 5, skewness in the legend",
                f.titled(vdf_plot(c5, 'x', false, f.height), "bin 5"), {5}, n);
  draw_fig2a_alpha(f);
  // The maximum-likelihood α against the fit's lower limit, the paper's reading: the positive
  // tail of bin 9, at each e_n, with the paper's values.
  for (char c : {'x', 'y'}) {
    const double paper = c == 'x' ? 7.0 : 5.5;
    f.panels.draw(
        fmt::format("fig2a-alpha-umin-{}", c), "2a, left inset",
        fmt::format("maximum-likelihood alpha_{} of the positive tail of bin 9 against the fit's "
                    "lower limit u_min, Fisher errors, for each point, with a Gaussian's alpha "
                    "on the same grid and the paper's {:g}",
                    c, paper),
        f.titled(alpha_umin_plot(f.curves_in_bin(9), c, true, paper,
                                 fmt::format("paper: \u03b1_{} = {:g}", c, paper), f.height),
                 "bin 9, u > 0"),
        {9}, n);
  }
}

// The strongest and the weakest dissipation (smallest and largest e_n).
std::pair<const FigurePoint*, const FigurePoint*> extreme_points(const FigureContext& f) {
  const auto by_value = [](const FigurePoint& a, const FigurePoint& b) {
    return a.value < b.value;
  };
  return {&*std::min_element(f.points.begin(), f.points.end(), by_value),
          &*std::max_element(f.points.begin(), f.points.end(), by_value)};
}

void draw_fig2b(const FigureContext& f) {
  f.vdf_panels("fig2b", "2b", 'y', true, {9, 5, 14});
  const auto [lo, hi] = extreme_points(f);
  // Bins 5 and 14 are mirror images across the centre line: P_5(u_y) over P_14(-u_y).
  std::vector<BinCurve> mirror;
  for (const FigurePoint* p : {lo, hi}) {
    mirror.push_back({p->run.get(), paper_bin(5, p->run->bins), p->label + ": bin 5, P(u_y)"});
    mirror.push_back(
        {p->run.get(), paper_bin(14, p->run->bins), p->label + ": bin 14, P(\u2212u_y)", true});
  }
  f.panels.draw("fig2b-uy-mirror", "2b",
                "P(u_y) of bin 5 over P(-u_y) of bin 14 at the smallest and largest e_n",
                f.titled(vdf_plot(mirror, 'y', false, f.height), "bins 5 and 14, mirrored"),
                {5, 14}, 2);
}

// Figure 3: the profiles; 3b the correlations at the strongest dissipation, and g(x) at the
// weakest.
void draw_fig3(const FigureContext& f) {
  f.profile_panels("fig3a", "3a");
  const auto [lo, hi] = extreme_points(f);
  const auto bins_of = [&](const FigurePoint& p) {
    std::vector<BinCurve> c;
    for (int k : {1, 5, 9})
      c.push_back({p.run.get(), paper_bin(k, p.run->bins), fmt::format("bin {}", k)});
    return c;
  };
  const std::string lo_text = value_text(lo->value), hi_text = value_text(hi->value);
  f.panels.draw(
      fmt::format("fig3b-g-en{}", lo_text), "3b", "g(x) in bins 1, 5, 9 at the smallest e_n",
      f.titled(correlation_plot(bins_of(*lo), "g", f.height), "e_n = " + lo_text), {1, 5, 9}, 1);
  f.panels.draw(fmt::format("fig3b-cxx-en{}", lo_text), "3b, upper inset",
                "C_xx(x) in bins 1, 5, 9 at the smallest e_n",
                f.titled(correlation_plot(bins_of(*lo), "cxx", f.height), "e_n = " + lo_text),
                {1, 5, 9}, 1);
  f.panels.draw(fmt::format("fig3b-g-en{}", hi_text), "3b, lower inset",
                "g(x) in bins 1, 5, 9 at the largest e_n",
                f.titled(correlation_plot(bins_of(*hi), "g", f.height), "e_n = " + hi_text),
                {1, 5, 9}, 1);
}

void draw_fig2_3(const FigureContext& f) {
  draw_fig2a(f);
  draw_fig2b(f);
  draw_fig3(f);
}

// ---- figure 4: rough walls ----------------------------------------------------------------

bool is_fig4_density(const SweepKind& k) {
  return one_key(k, "system.area_fraction") && std::isfinite(k.beta_w) && !smooth_walls(k);
}

void draw_fig4_density(const FigureContext& f) {
  f.vdf_panels("fig4", "4", 'x', false, {1});
  f.vdf_panels("fig4", "4, upper inset", 'x', false, {9});
  f.vdf_panels("fig4", "4 (text)", 'y', false, {1, 9});
}

bool is_fig4_roughness(const SweepKind& k) {
  return one_key(k, "collisions.beta_w");
}

void draw_fig4_roughness(const FigureContext& f) {
  f.vdf_panels("fig4-inset", "4, lower inset", 'x', false, {1});
  f.panels.draw("fig5-cx-bin1", "5", "P(c_x) in bin 1 for each point, lab frame",
                f.titled(cx_plot(f.curves_in_bin(1), f.height), "bin 1"), {1}, f.points.size());
}

// ---- the tails' density dependence: area fraction, smooth walls, dissipative --------------

bool is_alpha_density(const SweepKind& k) {
  return one_key(k, "system.area_fraction") && smooth_walls(k) && dissipative(k);
}

void draw_alpha_density(const FigureContext& f) {
  std::vector<ScalarSeries> alpha;
  for (char c : {'x', 'y'}) {
    ScalarSeries s{fmt::format("\u03b1_{}, bin 9, u_{} > 0", c, c), {}, {}, {}};
    for (const FigurePoint& p : f.points) {
      double a = 0, e = 0;
      tail_exponent(*p.run, c, true, paper_bin(9, p.run->bins), a, e);
      s.x.push_back(p.value);
      s.y.push_back(a);
      s.y_err.push_back(e);
    }
    alpha.push_back(std::move(s));
  }
  f.panels.draw(
      "alpha-density", "Sec. IV",
      "tail exponents of bin 9's positive tails against the area fraction",
      f.titled(scalar_plot(alpha, "\u03bd", "\u03b1", false, f.height), "power-law exponents"), {9},
      f.points.size());
  f.vdf_panels("alpha-density", "-", 'x', true, {9});
  f.vdf_panels("alpha-density", "-", 'y', true, {9});
  f.profile_panels("alpha-density", "-");
}

// ---- any other sweep ----------------------------------------------------------------------

bool any_sweep(const SweepKind&) {
  return true;
}

void draw_generic(const FigureContext& f) {
  f.vdf_panels("vdf", "-", 'x', false, {1, 5, 9});
  f.profile_panels("profiles", "-");
}

constexpr std::array<PaperFigure, 6> kFigures = {{
    {"fig1", "area fraction, smooth walls, quasi-elastic", is_fig1, draw_fig1},
    {"alpha-density", "area fraction, smooth walls, e_n < 0.95", is_alpha_density,
     draw_alpha_density},
    {"fig2-3", "restitution e_n", is_fig2_3, draw_fig2_3},
    {"fig4-density", "area fraction, rough walls", is_fig4_density, draw_fig4_density},
    {"fig4-roughness", "wall roughness beta_w", is_fig4_roughness, draw_fig4_roughness},
    {"generic", "any other sweep", any_sweep, draw_generic},
}};

}  // namespace

std::string value_text(const nlohmann::json& v) {
  if (v.is_number()) return fmt::format("{:g}", v.get<double>());
  if (v.is_string()) return v.get<std::string>();
  return v.dump();
}

int paper_bin(int k, int n) {
  if (n == 18) return k;
  return std::clamp(static_cast<int>(std::lround((k - 0.5) * n / 18.0 + 0.5)), 1, n);
}

std::span<const PaperFigure> paper_figures() {
  return kFigures;
}

const PaperFigure* find_figure(std::string_view name) {
  for (const PaperFigure& f : kFigures)
    if (f.name == name) return &f;
  return nullptr;
}

const PaperFigure& recognise_figure(const SweepKind& kind) {
  for (const PaperFigure& f : kFigures)
    if (f.recognises(kind)) return f;
  return kFigures.back();
}

PanelWriter::PanelWriter(std::filesystem::path out, int width, int height,
                         render::FigureFormat format, std::string source, bool quiet)
    : out_(std::move(out)),
      width_(width),
      height_(height),
      format_(format),
      source_(std::move(source)),
      quiet_(quiet) {}

void PanelWriter::draw(const std::string& stem, const std::string& panel, const std::string& what,
                       render::PlotSpec spec, const std::vector<int>& bins, std::size_t points) {
  const std::string file = stem + "." + render::extension_of(format_);
  render::Figure figure{{std::move(spec)},
                        {{0, 0, width_, height_}},
                        width_,
                        height_,
                        source_ + ", panel " + file + ": " + what};
  render::write_figure(out_ / file, figure);
  index_.push_back({{"file", file},
                    {"data", stem + ".csv"},
                    {"panel", panel},
                    {"what", what},
                    {"bins", bins},
                    {"points", points}});
  if (!quiet_) fmt::print("{}\n", (out_ / file).string());
}

std::vector<BinCurve> FigureContext::curves_in_bin(int k) const {
  std::vector<BinCurve> c;
  for (const FigurePoint& p : points)
    c.push_back({p.run.get(), paper_bin(k, p.run->bins), p.label});
  return c;
}

std::vector<Labelled> FigureContext::all_runs() const {
  std::vector<Labelled> r;
  for (const FigurePoint& p : points) r.push_back({p.run.get(), p.label});
  return r;
}

render::PlotSpec FigureContext::titled(render::PlotSpec spec, const std::string& title) const {
  spec.title = fixed_text.empty() ? title : title + "    (" + fixed_text + ")";
  return spec;
}

void FigureContext::vdf_panels(const std::string& prefix, const std::string& panel, char c,
                               bool log_x, const std::vector<int>& bins) const {
  for (int b : bins)
    panels.draw(
        fmt::format("{}-u{}-bin{}", prefix, c, b), panel,
        fmt::format("P(u_{})/P(0) in bin {} for each point{}", c, b, log_x ? ", log-log" : ""),
        titled(vdf_plot(curves_in_bin(b), c, log_x, height), fmt::format("bin {}", b)), {b},
        points.size());
}

void FigureContext::profile_panels(const std::string& prefix, const std::string& panel) const {
  for (const char* field : {"Ux", "T", "nu"})
    panels.draw(fmt::format("{}-{}", prefix, field), panel,
                fmt::format("profile of {} across the channel for each point", field),
                titled(profile_plot(all_runs(), field, height), "profiles"), {}, points.size());
}

}  // namespace gpf::figures
