#include "cli/figures_command.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>

#include "cli/plot_command.hpp"
#include "cli/plot_panels.hpp"
#include "cli/run_command.hpp"
#include "io/atomic_file.hpp"
#include "render/plot/figure_file.hpp"
#include "render/plot/plot_font.hpp"

namespace gpf {

namespace {

using nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Point {
  std::string folder;
  json parameters;
  double value = kNaN;  // the swept value (first key)
  std::string label;    // "ν = 0.3"
  std::unique_ptr<RunData> run;
};

// How a swept or fixed key is written on a plot.
std::string key_symbol(const std::string& key) {
  if (key == "system.area_fraction") return "\u03bd";
  if (key == "collisions.e_n") return "e_n";
  if (key == "collisions.beta_w") return "\u03b2_w";
  if (key == "collisions.e_w") return "e_w";
  const auto dot = key.rfind('.');
  return dot == std::string::npos ? key : key.substr(dot + 1);
}

std::string value_text(const json& v) {
  if (v.is_number()) return fmt::format("{:g}", v.get<double>());
  if (v.is_string()) return v.get<std::string>();
  return v.dump();
}

// A number with a real minus sign, as on the axes.
std::string signed_text(double v, int decimals) {
  const std::string s = fmt::format("{:.{}f}", std::fabs(v), decimals);
  return v < 0 && s.find_first_not_of("0.") != std::string::npos ? "\u2212" + s : s;
}

std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// A scene value of a point from its summary.json ("collisions.beta_w" -> scene.collisions.beta_w).
double scene_value(const std::filesystem::path& summary, const std::string& key) {
  try {
    const json j = json::parse(read_text(summary));
    const auto dot = key.find('.');
    const json& v = j.at("scene").at(key.substr(0, dot)).at(key.substr(dot + 1));
    return v.is_number() ? v.get<double>() : kNaN;
  } catch (const std::exception&) {
    return kNaN;
  }
}

// Bin k of the paper's 18 in a run of n bins (the same place across the channel).
int paper_bin(int k, int n) {
  if (n == 18) return k;
  return std::clamp(static_cast<int>(std::lround((k - 0.5) * n / 18.0 + 0.5)), 1, n);
}

class Drawer {
 public:
  Drawer(const std::filesystem::path& out, int width, int height, render::FigureFormat format,
         std::string source, bool quiet)
      : out_(out),
        width_(width),
        height_(height),
        format_(format),
        source_(std::move(source)),
        quiet_(quiet) {}

  // Writes <stem>.<format> and <stem>.csv, and lists them.
  void draw(const std::string& stem, const std::string& panel, const std::string& what,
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
  const json& index() const { return index_; }

 private:
  std::filesystem::path out_;
  int width_, height_;
  render::FigureFormat format_;
  std::string source_;
  bool quiet_;
  json index_ = json::array();
};

}  // namespace

std::string detect_figure(const std::vector<std::string>& keys, double beta_w, double e_n) {
  if (keys.size() != 1) return "generic";
  if (keys[0] == "collisions.e_n") return "fig2-3";
  if (keys[0] == "collisions.beta_w") return "fig4-roughness";
  if (keys[0] == "system.area_fraction") {
    if (!std::isfinite(beta_w)) return "generic";
    // The paper's smooth walls are beta_w = 0.9, its rough ones 0.1; its density series are
    // quasi-elastic (e_n = 0.99), a dissipative one is the tails' density dependence.
    if (beta_w < 0.5) return "fig4-density";
    return std::isfinite(e_n) && e_n < 0.95 ? "alpha-density" : "fig1";
  }
  return "generic";
}

int figures_command(const FiguresOptions& o) {
  int width = 0, height = 0;
  try {
    parse_size(o.size, width, height);
  } catch (const std::invalid_argument& e) {
    fmt::print(stderr, "gpf: error: {}\n", e.what());
    return kExitUsage;
  }
  const std::optional<render::FigureFormat> format = render::figure_format("figure." + o.format);
  if (!format) {
    fmt::print(stderr, "gpf: error: --format '{}' is not one of png, svg, pdf\n", o.format);
    return kExitUsage;
  }
  const std::filesystem::path index_path = o.dir / "index.json";
  json index;
  std::vector<std::string> keys;
  try {
    if (!std::filesystem::is_regular_file(index_path))
      throw std::runtime_error(index_path.string() +
                               ": no such file (not a gpf sweep directory; see gpf sweep)");
    index = json::parse(read_text(index_path));
    keys = index.at("keys").get<std::vector<std::string>>();
    if (!index.at("points").is_array()) throw std::runtime_error("points is not a list");
  } catch (const json::exception& e) {
    fmt::print(stderr, "gpf: error: {}: not a gpf sweep index ({})\n", index_path.string(),
               e.what());
    return kExitFailure;
  } catch (const std::exception& e) {
    fmt::print(stderr, "gpf: error: {}\n", e.what());
    return kExitFailure;
  }

  // The finished points (a partly finished sweep draws what it has). With replicas, a point is
  // its replica group: the replicas' mean from combined.h5, with the replica errors as error
  // bars.
  const bool replicas = index.contains("replica_groups") && index["replica_groups"].is_array();
  const json& entries = replicas ? index["replica_groups"] : index.at("points");
  std::vector<Point> points;
  json missing = json::array();
  // A replica group is unsteady when any of its replicas is.
  std::set<std::string> unsteady_groups;
  if (replicas)
    for (const json& r : index.at("points"))
      if (r.contains("balances_steady") && r["balances_steady"] == false)
        unsteady_groups.insert(r.value("replica_of", ""));
  for (const json& p : entries) {
    Point pt;
    pt.folder = p.value("folder", "");
    pt.parameters = p.value("parameters", json::object());
    const std::filesystem::path file = o.dir / pt.folder / (replicas ? "combined.h5" : "run.h5");
    const std::string status = p.value(replicas ? "state" : "status", "unknown");
    try {
      pt.run = std::make_unique<RunData>(load_run(file));
    } catch (const std::exception& e) {
      missing.push_back({{"folder", pt.folder}, {"status", status}, {"reason", e.what()}});
      continue;
    }
    if (!keys.empty() && pt.parameters.contains(keys[0]) && pt.parameters[keys[0]].is_number())
      pt.value = pt.parameters[keys[0]].get<double>();
    for (const std::string& k : keys)
      if (pt.parameters.contains(k))
        pt.label +=
            (pt.label.empty() ? "" : ", ") + key_symbol(k) + " = " + value_text(pt.parameters[k]);
    if (pt.label.empty()) pt.label = pt.folder == "." ? index.value("name", "run") : pt.folder;
    // A point whose balances are off is drawn, but says so in every legend it appears in.
    if ((p.contains("balances_steady") && p["balances_steady"] == false) ||
        unsteady_groups.count(pt.folder))
      pt.label += " (not steady)";
    points.push_back(std::move(pt));
  }
  if (points.empty()) {
    fmt::print(stderr,
               "gpf: error: {}: none of the {} points has a finished {} yet; nothing "
               "drawn\n",
               o.dir.string(), entries.size(), replicas ? "combined.h5" : "run.h5");
    return kExitFailure;
  }

  // combined.json holds the scene under the same key as summary.json.
  const std::filesystem::path first_summary =
      o.dir / points.front().folder / (replicas ? "combined.json" : "summary.json");
  json fixed = json::object();
  for (const char* k : {"system.area_fraction", "collisions.e_n", "collisions.beta_w"}) {
    if (std::find(keys.begin(), keys.end(), k) != keys.end()) continue;
    const double v = scene_value(first_summary, k);
    fixed[k] = std::isfinite(v) ? json(v) : json(nullptr);
  }
  const double beta_w =
      fixed.contains("collisions.beta_w") && fixed["collisions.beta_w"].is_number()
          ? fixed["collisions.beta_w"].get<double>()
          : kNaN;
  const double e_n = fixed.contains("collisions.e_n") && fixed["collisions.e_n"].is_number()
                         ? fixed["collisions.e_n"].get<double>()
                         : kNaN;
  const std::string figure = detect_figure(keys, beta_w, e_n);
  std::string fixed_text;
  for (auto it = fixed.begin(); it != fixed.end(); ++it)
    if (it.value().is_number())
      fixed_text +=
          (fixed_text.empty() ? "" : ", ") + key_symbol(it.key()) + " = " + value_text(it.value());

  // The font first: without it no directory is made either.
  const std::filesystem::path out = o.out.empty() ? o.dir / "figures" : o.out;
  try {
    render::PlotFont font;
  } catch (const std::exception& e) {
    fmt::print(stderr, "gpf: error: {}\n", e.what());
    return kExitFailure;
  }
  try {
    std::filesystem::create_directories(out);
  } catch (const std::exception& e) {
    fmt::print(stderr, "gpf: error: cannot create {}: {}\n", out.string(), e.what());
    return kExitFailure;
  }
  Drawer drawer(out, width, height, *format,
                fmt::format("gpf figures {} (figure {})", o.dir.string(), figure), o.quiet);
  Drawer& d = drawer;
  const int h = height;
  const std::size_t n = points.size();
  const auto curves_in_bin = [&](int k) {
    std::vector<BinCurve> c;
    for (const Point& p : points) c.push_back({p.run.get(), paper_bin(k, p.run->bins), p.label});
    return c;
  };
  const auto all_runs = [&] {
    std::vector<Labelled> r;
    for (const Point& p : points) r.push_back({p.run.get(), p.label});
    return r;
  };
  const auto titled = [&](render::PlotSpec s, const std::string& t) {
    s.title = fixed_text.empty() ? t : t + "    (" + fixed_text + ")";
    return s;
  };
  const auto vdf_panels = [&](const std::string& prefix, const std::string& panel, char c,
                              bool log_x, const std::vector<int>& bins) {
    for (int b : bins) {
      d.draw(fmt::format("{}-u{}-bin{}", prefix, c, b), panel,
             fmt::format("P(u_{})/P(0) in bin {} for each point{}", c, b, log_x ? ", log-log" : ""),
             titled(vdf_plot(curves_in_bin(b), c, log_x, h), fmt::format("bin {}", b)), {b}, n);
    }
  };
  const auto profile_panels = [&](const std::string& prefix, const std::string& panel) {
    for (const char* f : {"Ux", "T", "nu"})
      d.draw(fmt::format("{}-{}", prefix, f), panel,
             fmt::format("profile of {} across the channel for each point", f),
             titled(profile_plot(all_runs(), f, h), "profiles"), {}, n);
  };

  try {
    if (figure == "fig1") {
      vdf_panels("fig1a", "1a", 'x', false, {1, 5, 9});
      vdf_panels("fig1a", "1a", 'y', false, {1, 5, 9});
      // Kn of the centre bins (9, 10): measured, from the collision rate and mean speed there,
      // and Enskog's formula at their measured nu; runs without bin-wise Kn give the channel's.
      ScalarSeries measured{"measured, bins 9-10", {}, {}, {}};
      ScalarSeries enskog{"Enskog's l_f at the measured \u03bd", {}, {}, {}};
      for (const Point& p : points) {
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
      d.draw("fig1a-Kn", "1a, left inset",
             "Knudsen number of the centre bins against the area fraction: measured and Enskog's",
             titled(scalar_plot({measured, enskog}, "\u03bd", "Kn", true, h), "Kn"), {9, 10}, n);
      profile_panels("fig1b", "1b");
    } else if (figure == "fig2-3") {
      vdf_panels("fig2a", "2a", 'x', false, {9, 1});
      // Bin 5: the skewness of each point in the legend.
      std::vector<BinCurve> c5 = curves_in_bin(5);
      for (BinCurve& c : c5)
        c.label += ", skew " + signed_text(c.run->skew_ux[static_cast<std::size_t>(c.bin - 1)], 2);
      d.draw("fig2a-ux-bin5", "2a, lower inset", "P(u_x)/P(0) in bin 5, skewness in the legend",
             titled(vdf_plot(c5, 'x', false, h), "bin 5"), {5}, n);
      // α at the centre: the tails of bins 9 and 10 (mirror images), both signs, weighted by
      // their errors; beside each, the α the same fits give for a Gaussian (their mean).
      std::vector<ScalarSeries> alpha;
      double range_lo = kNaN, range_hi = kNaN;  // of the fits used, |u|/σ
      for (char c : {'x', 'y'}) {
        ScalarSeries s{fmt::format("\u03b1_{}", c), {}, {}, {}};
        ScalarSeries gs{fmt::format("\u03b1_{} of a Gaussian, same fit ranges", c), {}, {}, {}};
        for (const Point& p : points) {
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
              range_hi = std::isnan(range_hi) ? t.range[2 * b + 1]
                                              : std::max(range_hi, t.range[2 * b + 1]);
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
              ? fmt::format("least squares on log-log over |u|/\u03c3 in [{:.1f}, {:.1f}]",
                            range_lo, range_hi)
              : std::string("no tail fit succeeded");
      render::PlotSpec alpha_spec = scalar_plot(alpha, "e_n", "\u03b1", false, h);
      // The Gaussian references: dashed, in the colour of their exponent, no markers.
      for (std::size_t k = 1; k < alpha_spec.series.size(); k += 2) {
        render::Series& g = alpha_spec.series[k];
        g.colour = alpha_spec.series[k - 1].colour;
        g.line = render::LineStyle::dashed;
        g.marker = render::Marker::none;
      }
      d.draw("fig2a-alpha", "2a, left inset",
             "tail exponents alpha_x, alpha_y at the centre (bins 9, 10, both tails) against e_n, "
             "with the alpha of a Gaussian over the same ranges; " +
                 range_text,
             titled(std::move(alpha_spec), "power-law exponents (" + range_text + ")"), {9, 10}, n);
      // The maximum-likelihood α against the fit's lower limit, the paper's reading: the
      // positive tail of bin 9, at each e_n, with the paper's values.
      for (char c : {'x', 'y'}) {
        const double paper = c == 'x' ? 7.0 : 5.5;
        d.draw(fmt::format("fig2a-alpha-umin-{}", c), "2a, left inset",
               fmt::format("maximum-likelihood alpha_{} of the positive tail of bin 9 against the "
                           "fit's lower limit u_min, Fisher errors, for each point, with a "
                           "Gaussian's alpha on the same grid and the paper's {:g}",
                           c, paper),
               titled(alpha_umin_plot(curves_in_bin(9), c, true, paper,
                                      fmt::format("paper: \u03b1_{} = {:g}", c, paper), h),
                      "bin 9, u > 0"),
               {9}, n);
      }
      vdf_panels("fig2b", "2b", 'y', true, {9, 5, 14});
      // The strongest and the weakest dissipation (smallest and largest e_n).
      const auto by_value = [](const Point& a, const Point& b) { return a.value < b.value; };
      const Point& lo = *std::min_element(points.begin(), points.end(), by_value);
      const Point& hi = *std::max_element(points.begin(), points.end(), by_value);
      // Bins 5 and 14 are mirror images across the centre line: P_5(u_y) over P_14(-u_y).
      std::vector<BinCurve> mirror;
      for (const Point* p : {&lo, &hi}) {
        mirror.push_back({p->run.get(), paper_bin(5, p->run->bins), p->label + ": bin 5, P(u_y)"});
        mirror.push_back(
            {p->run.get(), paper_bin(14, p->run->bins), p->label + ": bin 14, P(\u2212u_y)", true});
      }
      d.draw("fig2b-uy-mirror", "2b",
             "P(u_y) of bin 5 over P(-u_y) of bin 14 at the smallest and largest e_n",
             titled(vdf_plot(mirror, 'y', false, h), "bins 5 and 14, mirrored"), {5, 14}, 2);
      profile_panels("fig3a", "3a");
      // Figure 3b: correlations at the strongest dissipation, and g(x) at the weakest.
      const auto bins_of = [&](const Point& p) {
        std::vector<BinCurve> c;
        for (int k : {1, 5, 9})
          c.push_back({p.run.get(), paper_bin(k, p.run->bins), fmt::format("bin {}", k)});
        return c;
      };
      const std::string lo_text = value_text(lo.value), hi_text = value_text(hi.value);
      d.draw(fmt::format("fig3b-g-en{}", lo_text), "3b", "g(x) in bins 1, 5, 9 at the smallest e_n",
             titled(correlation_plot(bins_of(lo), "g", h), "e_n = " + lo_text), {1, 5, 9}, 1);
      d.draw(fmt::format("fig3b-cxx-en{}", lo_text), "3b, upper inset",
             "C_xx(x) in bins 1, 5, 9 at the smallest e_n",
             titled(correlation_plot(bins_of(lo), "cxx", h), "e_n = " + lo_text), {1, 5, 9}, 1);
      d.draw(fmt::format("fig3b-g-en{}", hi_text), "3b, lower inset",
             "g(x) in bins 1, 5, 9 at the largest e_n",
             titled(correlation_plot(bins_of(hi), "g", h), "e_n = " + hi_text), {1, 5, 9}, 1);
    } else if (figure == "fig4-density") {
      vdf_panels("fig4", "4", 'x', false, {1});
      vdf_panels("fig4", "4, upper inset", 'x', false, {9});
      vdf_panels("fig4", "4 (text)", 'y', false, {1, 9});
    } else if (figure == "fig4-roughness") {
      vdf_panels("fig4-inset", "4, lower inset", 'x', false, {1});
      d.draw("fig5-cx-bin1", "5", "P(c_x) in bin 1 for each point, lab frame",
             titled(cx_plot(curves_in_bin(1), h), "bin 1"), {1}, n);
    } else if (figure == "alpha-density") {
      std::vector<ScalarSeries> alpha;
      for (char c : {'x', 'y'}) {
        ScalarSeries s{fmt::format("\u03b1_{}, bin 9, u_{} > 0", c, c), {}, {}, {}};
        for (const Point& p : points) {
          double a = 0, e = 0;
          tail_exponent(*p.run, c, true, paper_bin(9, p.run->bins), a, e);
          s.x.push_back(p.value);
          s.y.push_back(a);
          s.y_err.push_back(e);
        }
        alpha.push_back(std::move(s));
      }
      d.draw("alpha-density", "Sec. IV",
             "tail exponents of bin 9's positive tails against the area fraction",
             titled(scalar_plot(alpha, "\u03bd", "\u03b1", false, h), "power-law exponents"), {9},
             n);
      vdf_panels("alpha-density", "-", 'x', true, {9});
      vdf_panels("alpha-density", "-", 'y', true, {9});
      profile_panels("alpha-density", "-");
    } else {
      vdf_panels("vdf", "-", 'x', false, {1, 5, 9});
      profile_panels("profiles", "-");
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "gpf: error: {}\n", e.what());
    return kExitFailure;
  }

  json used = json::array();
  std::set<std::string> commits;
  for (const Point& p : points) {
    used.push_back({{"folder", p.folder}, {"parameters", p.parameters}});
    commits.insert(p.run->commit);
  }
  const json result = {{"sweep", index.value("name", "")},
                       {"dir", o.dir.string()},
                       {"figure", figure},
                       {"keys", keys},
                       {"fixed", fixed},
                       {"points_used", used},
                       {"points_missing", missing},
                       // The builds that made the runs drawn (one, unless the sweep mixes them).
                       {"runs_commit", commits.size() == 1 ? json(*commits.begin())
                                                           : json(std::vector<std::string>(
                                                                 commits.begin(), commits.end()))},
                       {"panels", d.index()}};
  try {
    write_file_atomically(out / "figures.json", result.dump(2) + "\n");
  } catch (const std::exception& e) {
    fmt::print(stderr, "gpf: error: {}\n", e.what());
    return kExitFailure;
  }
  if (!o.quiet)
    fmt::print("{}: {} panels of {} from {} of {} points\n", (out / "figures.json").string(),
               d.index().size(), figure, points.size(), entries.size());
  return kExitOk;
}

}  // namespace gpf
