#include "figures/plot_panels.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "h5md/h5md_reader.hpp"

namespace gpf {

using render::Axis;
using render::AxisScale;
using render::LineStyle;
using render::Marker;
using render::PlotSpec;
using render::PlotStyle;
using render::Series;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<double> read(const H5mdReader& r, const std::string& path, std::size_t expected) {
  Observable o = r.read(path);
  if (expected && o.values.size() != expected)
    throw std::runtime_error(fmt::format("{}: /observables/{} has {} values, expected {}",
                                         r.path().string(), path, o.values.size(), expected));
  return std::move(o.values);
}

// Row of a bins x n array.
std::vector<double> row(const std::vector<double>& a, int bins, int bin0) {
  const std::size_t n = a.size() / static_cast<std::size_t>(bins);
  return {a.begin() + static_cast<std::ptrdiff_t>(bin0 * n),
          a.begin() + static_cast<std::ptrdiff_t>((bin0 + 1) * n)};
}

std::vector<double> centres(const std::vector<double>& edges) {
  std::vector<double> c;
  for (std::size_t i = 0; i + 1 < edges.size(); ++i) c.push_back(0.5 * (edges[i] + edges[i + 1]));
  return c;
}

using render::paper_reference;
using render::paper_series;
using render::paper_unit_px;

Series gaussian(double lo, double hi, bool positive_only, int height) {
  Series g = paper_reference("Gaussian", {0, 0, 0, 255}, height);
  const int n = 400;
  for (int i = 0; i <= n; ++i) {
    const double u = positive_only ? std::exp(std::log(lo) + (std::log(hi) - std::log(lo)) * i / n)
                                   : lo + (hi - lo) * i / n;
    g.x.push_back(u);
    g.y.push_back(std::exp(-0.5 * u * u));
  }
  return g;
}

// The component's letter for labels; anything but 'x' is the wall-normal one.
char axis_letter(char component) {
  return component == 'x' ? 'x' : 'y';
}

}  // namespace

RunData load_run(const std::filesystem::path& path) {
  const H5mdReader r(path);
  RunData d;
  d.path = path;
  d.scales = r.header().scales;
  d.y = read(r, "profiles/y", 0);
  d.bins = static_cast<int>(d.y.size());
  if (d.bins < 1) throw std::runtime_error(path.string() + ": /observables/profiles/y is empty");
  const auto nb = static_cast<std::size_t>(d.bins);
  if (!(d.scales.width > 0) || !(d.scales.velocity > 0) || !(d.scales.temperature > 0))
    throw std::runtime_error(path.string() +
                             ": /observables lacks the scale attributes W, velocity_scale and "
                             "temperature_scale");
  d.Ux = read(r, "profiles/Ux", nb);
  d.Ux_err = read(r, "profiles/Ux_err", nb);
  d.T = read(r, "profiles/T", nb);
  d.T_err = read(r, "profiles/T_err", nb);
  d.nu = read(r, "profiles/nu", nb);
  d.nu_err = read(r, "profiles/nu_err", nb);
  d.skew_ux = read(r, "profiles/skew_ux", nb);
  d.edges_u = read(r, "vdf/edges_u", 0);
  if (d.edges_u.size() < 2) throw std::runtime_error(path.string() + ": vdf/edges_u too short");
  d.ux = read(r, "vdf/ux", nb * (d.edges_u.size() - 1));
  d.uy = read(r, "vdf/uy", nb * (d.edges_u.size() - 1));
  d.edges_cx = read(r, "vdf/edges_cx", 0);
  if (d.edges_cx.size() < 2) throw std::runtime_error(path.string() + ": vdf/edges_cx too short");
  d.cx = read(r, "vdf/cx", nb * (d.edges_cx.size() - 1));
  d.ux_P0 = read(r, "vdf/ux_P0", nb);
  d.uy_P0 = read(r, "vdf/uy_P0", nb);
  d.dx = read(r, "pair_correlation/dx", 0);
  d.g = read(r, "pair_correlation/g", nb * d.dx.size());
  d.g_err = read(r, "pair_correlation/g_err", nb * d.dx.size());
  d.cxx = read(r, "velocity_correlation/Cxx", nb * d.dx.size());
  d.length = r.header().length;
  const std::vector<std::string> have = r.observables();
  const auto has = [&](const std::string& p) {
    return std::binary_search(have.begin(), have.end(), p);
  };
  if (has("sampling/fluctuation_mean"))
    d.fluctuation_mean = static_cast<int>(read(r, "sampling/fluctuation_mean", 1).front());
  // The MLE tails are newer than the rest: runs without them still plot.
  if (has("tails/mle_umin")) {
    d.mle_umin = read(r, "tails/mle_umin", 0);
    d.mle_alpha_umin_gaussian = read(r, "tails/mle_alpha_umin_gaussian", d.mle_umin.size());
  }
  const auto tail = [&](const std::string& name) {
    RunData::Tail t;
    t.alpha = read(r, "tails/alpha_" + name, nb);
    t.alpha_err = read(r, "tails/alpha_" + name + "_err", nb);
    t.range = read(r, "tails/range_" + name, 2 * nb);
    t.alpha_gaussian = read(r, "tails/alpha_gaussian_" + name, nb);
    if (!d.mle_umin.empty()) {
      t.mle_alpha_umin = read(r, "tails/mle_" + name + "/alpha_umin", nb * d.mle_umin.size());
      t.mle_alpha_umin_err =
          read(r, "tails/mle_" + name + "/alpha_umin_err", nb * d.mle_umin.size());
    }
    return t;
  };
  d.x_pos = tail("x_pos");
  d.x_neg = tail("x_neg");
  d.y_pos = tail("y_pos");
  d.y_neg = tail("y_neg");
  d.Kn = read(r, "Kn", 1).front();
  if (has("profiles/Kn") && has("profiles/Kn_enskog")) {
    d.Kn_bins = read(r, "profiles/Kn", nb);
    d.Kn_bins_err =
        has("profiles/Kn_err") ? read(r, "profiles/Kn_err", nb) : std::vector<double>(nb, kNaN);
    d.Kn_enskog = read(r, "profiles/Kn_enskog", nb);
  }
  if (const auto p = r.parameters()) d.commit = p->commit;
  return d;
}

std::string run_title(const std::filesystem::path& run_h5) {
  // Names are shown as they are, not as markup: "area_fraction=0.1" must not grow subscripts.
  const auto plain = [](std::string s) {
    std::replace(s.begin(), s.end(), '_', ' ');
    return s;
  };
  std::string fallback = plain(std::filesystem::absolute(run_h5).parent_path().filename().string());
  try {
    std::ifstream in(run_h5.parent_path() / "summary.json");
    if (!in) return fallback;
    std::ostringstream text;
    text << in.rdbuf();
    const nlohmann::json j = nlohmann::json::parse(text.str());
    const nlohmann::json& scene = j.at("scene");
    std::string title =
        fmt::format("{}: \u03bd = {:g}, e_n = {:g}", plain(j.value("name", fallback)),
                    scene.at("system").at("area_fraction").get<double>(),
                    scene.at("collisions").at("e_n").get<double>());
    // Without walls their roughness means nothing.
    if (scene.at("system").value("boundary_y", "walls") == "walls")
      title += fmt::format(", \u03b2_w = {:g}", scene.at("collisions").at("beta_w").get<double>());
    return title;
  } catch (const std::exception&) {
    return fallback;  // a title is no reason to refuse a plot
  }
}

std::vector<int> parse_bins(const std::string& text, int max) {
  std::vector<int> bins;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const std::string item = text.substr(start, comma - start);
    std::size_t used = 0;
    int b = 0;
    try {
      b = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (item.empty() || used != item.size() || b < 1 || b > max)
      throw std::invalid_argument(
          fmt::format("--bins: '{}' is not a bin; bins are numbered 1..{} (1 and {} at the walls)",
                      item, max, max));
    bins.push_back(b);
    start = comma + 1;
  }
  return bins;
}

PlotSpec vdf_plot(const std::vector<BinCurve>& curves, char component, bool log_x, int height) {
  PlotSpec p;
  p.style = PlotStyle::paper(height);
  const char c = axis_letter(component);
  p.x.label =
      log_x ? fmt::format("u_{}/σ_{}  (u_{} > 0)", c, c, c) : fmt::format("u_{}/σ_{}", c, c);
  p.y.label = fmt::format("P(u_{})/P(0)", c);
  p.y.scale = AxisScale::log10;
  if (log_x) p.x.scale = AxisScale::log10;
  double umax = 0, pmin = 1, pmax = 1;
  for (std::size_t k = 0; k < curves.size(); ++k) {
    const RunData& run = *curves[k].run;
    const int b = curves[k].bin - 1;
    const std::vector<double> u = centres(run.edges_u);
    const std::vector<double> P = row(component == 'x' ? run.ux : run.uy, run.bins, b);
    const double P0 = (component == 'x' ? run.ux_P0 : run.uy_P0)[static_cast<std::size_t>(b)];
    Series s = paper_series(static_cast<int>(k), height);
    s.label = curves[k].label;
    s.line_px = 0.8 * paper_unit_px(height);
    for (std::size_t i = 0; i < u.size(); ++i) {
      const double x = curves[k].mirrored ? -u[i] : u[i];
      if (log_x && !(x > 0)) continue;
      const double v = P0 > 0 ? P[i] / P0 : kNaN;
      s.x.push_back(x);
      s.y.push_back(v > 0 ? v : kNaN);  // empty bins break the line on the log axis
      if (v > 0) {
        umax = std::max(umax, std::fabs(u[i]));
        pmin = std::min(pmin, v);
        pmax = std::max(pmax, v);
      }
    }
    p.series.push_back(std::move(s));
  }
  // Room to the data's widest nonzero bin, and down to its smallest value (at most 1e-6: below,
  // a few counts in 1e8 samples are noise).
  umax = std::max(umax, 3.0);
  if (log_x) {
    p.x.lo = 0.1;
    p.x.hi = std::ceil(umax);
  } else {
    p.x.lo = -std::ceil(umax);
    p.x.hi = std::ceil(umax);
  }
  p.y.lo = std::max(1e-6, std::pow(10.0, std::floor(std::log10(pmin))));
  // P(0) = 1, but an asymmetric distribution (rough walls) peaks higher, away from u = 0.
  p.y.hi = std::max(3.0, 1.6 * pmax);
  p.series.push_back(gaussian(log_x ? 0.1 : -std::ceil(umax), std::ceil(umax), log_x, height));
  return p;
}

PlotSpec cx_plot(const std::vector<BinCurve>& curves, int height) {
  PlotSpec p;
  p.style = PlotStyle::paper(height);
  const bool gravity = curves.empty() || curves.front().run->scales.gravity;
  p.x.label = gravity ? "c_x/\u221a(gW)" : "c_x/\u221aT_0";
  p.y.label = "P(c_x)";
  for (std::size_t k = 0; k < curves.size(); ++k) {
    const RunData& run = *curves[k].run;
    const std::vector<double> c = centres(run.edges_cx);
    const std::vector<double> P = row(run.cx, run.bins, curves[k].bin - 1);
    Series s = paper_series(static_cast<int>(k), height);
    s.label = curves[k].label;
    s.line_px = 0.8 * paper_unit_px(height);
    // The density per unit of the plotted variable: P(c) dc = P(c / v) d(c / v).
    const double v = run.scales.velocity;
    for (std::size_t i = 0; i < c.size(); ++i) {
      s.x.push_back(c[i] / v);
      s.y.push_back(P[i] * v);
    }
    p.series.push_back(std::move(s));
  }
  return p;
}

PlotSpec profile_plot(const std::vector<Labelled>& runs, const std::string& field, int height) {
  PlotSpec p;
  p.style = PlotStyle::paper(height);
  p.x.label = "y/W";
  p.x.lo = 0;
  p.x.hi = 1;
  // With gravity off the scales are those of the initial temperature T0 (docs/file-format.md).
  const bool gravity = runs.empty() || runs.front().run->scales.gravity;
  if (field == "Ux") {
    p.y.label = gravity ? "U_x/\u221a(gW)" : "U_x/\u221aT_0";
  } else if (field == "T") {
    p.y.label = gravity ? "T/(gW)" : "T/T_0";
  } else if (field == "nu") {
    p.y.label = "\u03bd";
  } else {
    throw std::invalid_argument("profile_plot: field must be Ux, T or nu, not " + field);
  }
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const RunData& r = *runs[k].run;
    Series s = paper_series(static_cast<int>(k), height);
    s.label = runs[k].label;
    s.name = p.y.label;  // in the data file when there is no legend (one run)
    const std::vector<double>& v = field == "Ux" ? r.Ux : field == "T" ? r.T : r.nu;
    const std::vector<double>& e = field == "Ux" ? r.Ux_err : field == "T" ? r.T_err : r.nu_err;
    const double scale = field == "Ux"  ? r.scales.velocity
                         : field == "T" ? r.scales.temperature
                                        : 1.0;
    for (int b = 0; b < r.bins; ++b) {
      s.x.push_back(r.y[b] / r.scales.width);
      s.y.push_back(v[b] / scale);
      s.y_err.push_back(e[b] / scale);
    }
    p.series.push_back(std::move(s));
  }
  if (field != "Ux") p.y.lo = 0;  // T and ν are positive: from zero, as in the paper
  return p;
}

PlotSpec correlation_plot(const std::vector<BinCurve>& curves, const std::string& which,
                          int height) {
  PlotSpec p;
  p.style = PlotStyle::paper(height);
  p.x.label = "x/d";
  const bool g = which == "g";
  if (!g && which != "cxx")
    throw std::invalid_argument("correlation_plot: which must be g or cxx, not " + which);
  p.y.label = g ? "g(x)" : "C_xx(x)";
  double xmax = 0;
  for (std::size_t k = 0; k < curves.size(); ++k) {
    const RunData& r = *curves[k].run;
    const std::vector<double> v = row(g ? r.g : r.cxx, r.bins, curves[k].bin - 1);
    Series s = paper_series(static_cast<int>(k), height);
    s.label = curves[k].label;
    s.marker = Marker::none;
    s.x = r.dx;
    s.y = v;
    // run.h5 stores the counting error of g (pair_correlation/g_err), none of C_xx.
    if (g) {
      s.y_err = row(r.g_err, r.bins, curves[k].bin - 1);
      s.errors = render::ErrorStyle::band;
    }
    if (!r.dx.empty()) xmax = std::max(xmax, r.dx.back() + 0.5 * (r.dx[1] - r.dx[0]));
    p.series.push_back(std::move(s));
  }
  p.x.lo = 0;
  if (xmax > 0) p.x.hi = xmax;
  if (g) p.y.lo = 0;
  // C_xx about the bin-instantaneous mean: pairs of one bin at one time sum to u = 0, an offset
  // of -1/(n-1) for n disks in the bin.
  if (!g)
    for (std::size_t k = 0; k < curves.size(); ++k) {
      const RunData& r = *curves[k].run;
      if (r.fluctuation_mean != 0 || !(r.length > 0)) continue;
      const double h = r.scales.width / r.bins;
      const double n =
          r.nu[static_cast<std::size_t>(curves[k].bin - 1)] * r.length * h / (std::numbers::pi / 4);
      if (!(n > 1)) continue;
      Series base = paper_reference(fmt::format("−1/(n−1), n = {:.0f}: {}", n, curves[k].label),
                                    p.series[k].colour, height, true);
      base.name = base.label;
      base.x = {0, xmax > 0 ? xmax : 1};
      base.y = {-1 / (n - 1), -1 / (n - 1)};
      p.series.push_back(std::move(base));
    }
  // The reference: no correlation (g = 1, C = 0).
  Series ref = paper_reference("", {120, 120, 120, 255}, height, true);
  ref.name = g ? "uncorrelated (g = 1)" : "uncorrelated (C_xx = 0)";
  ref.x = {0, xmax > 0 ? xmax : 1};
  ref.y = {g ? 1.0 : 0.0, g ? 1.0 : 0.0};
  p.series.insert(p.series.begin(), ref);
  return p;
}

const RunData::Tail& run_tail(const RunData& run, char component, bool positive) {
  return component == 'x' ? (positive ? run.x_pos : run.x_neg) : (positive ? run.y_pos : run.y_neg);
}

void tail_exponent(const RunData& run, char component, bool positive, int bin, double& alpha,
                   double& err) {
  const RunData::Tail& t = run_tail(run, component, positive);
  alpha = t.alpha[static_cast<std::size_t>(bin - 1)];
  err = t.alpha_err[static_cast<std::size_t>(bin - 1)];
}

PlotSpec tails_plot(const std::vector<BinCurve>& curves, char component, int height) {
  PlotSpec p;
  p.style = PlotStyle::paper(height);
  const char c = axis_letter(component);
  p.x.label = fmt::format("|u_{}|/σ_{}", c, c);
  p.y.label = fmt::format("P(u_{})/P(0)", c);
  p.x.scale = p.y.scale = AxisScale::log10;
  double umax = 3, pmin = 1;
  int index = 0;
  for (const BinCurve& cv : curves) {
    const RunData& r = *cv.run;
    const int b = cv.bin - 1;
    const std::vector<double> u = centres(r.edges_u);
    const std::vector<double> P = row(component == 'x' ? r.ux : r.uy, r.bins, b);
    const double P0 = (component == 'x' ? r.ux_P0 : r.uy_P0)[static_cast<std::size_t>(b)];
    for (bool positive : {true, false}) {
      Series s = paper_series(index, height);
      s.line = LineStyle::none;
      if (!positive)
        s.marker = s.marker == Marker::square ? Marker::open_square : Marker::open_circle;
      for (std::size_t i = 0; i < u.size(); ++i) {
        if (positive ? !(u[i] > 0) : !(u[i] < 0)) continue;
        const double v = P0 > 0 ? P[i] / P0 : kNaN;
        if (!(v > 0)) continue;
        s.x.push_back(std::fabs(u[i]));
        s.y.push_back(v);
        umax = std::max(umax, std::fabs(u[i]));
        pmin = std::min(pmin, v);
      }
      // The fitted power law over its range, anchored to the histogram inside that range (the
      // file keeps the exponent, not the amplitude: log A is the mean of log P + α log u).
      double alpha = 0, err = 0;
      tail_exponent(r, component, positive, cv.bin, alpha, err);
      const RunData::Tail& t =
          component == 'x' ? (positive ? r.x_pos : r.x_neg) : (positive ? r.y_pos : r.y_neg);
      const double lo = t.range[2 * static_cast<std::size_t>(b)];
      const double hi = t.range[2 * static_cast<std::size_t>(b) + 1];
      std::string fit = "fit refused";
      if (std::isfinite(alpha) && lo > 0 && hi > lo) {
        double sum = 0;
        int n = 0;
        for (std::size_t i = 0; i < s.x.size(); ++i)
          if (s.x[i] >= lo && s.x[i] <= hi) {
            sum += std::log(s.y[i]) + alpha * std::log(s.x[i]);
            ++n;
          }
        if (n > 0) {
          Series line;
          line.name = fmt::format("fit |u|^-α, {}, u_{} {} 0", cv.label, c, positive ? ">" : "<");
          line.colour = s.colour;
          line.line = positive ? LineStyle::solid : LineStyle::dashed;
          line.line_px = 1.6 * paper_unit_px(height);
          line.dash_px = 8 * paper_unit_px(height);
          for (int i = 0; i <= 20; ++i) {
            const double x = lo * std::pow(hi / lo, i / 20.0);
            line.x.push_back(x);
            line.y.push_back(std::exp(sum / n) * std::pow(x, -alpha));
          }
          p.series.push_back(std::move(line));
        }
        fit = fmt::format("α = {:.2f} ± {:.2f}", alpha, err);
      }
      s.label = fmt::format("{}, u_{} {} 0: {}", cv.label, c, positive ? ">" : "<", fit);
      p.series.push_back(std::move(s));
      ++index;
    }
  }
  p.x.lo = 0.3;
  p.x.hi = std::ceil(umax);
  p.y.lo = std::max(1e-6, std::pow(10.0, std::floor(std::log10(pmin))));
  p.y.hi = 3;
  Series gauss = gaussian(0.3, std::ceil(umax), true, height);
  p.series.push_back(std::move(gauss));
  return p;
}

PlotSpec alpha_umin_plot(const std::vector<BinCurve>& curves, char component, bool positive,
                         double reference, const std::string& reference_label, int height) {
  PlotSpec p;
  p.style = PlotStyle::paper(height);
  const char c = axis_letter(component);
  p.x.label = fmt::format("u_min = lower limit of the fit, |u_{}|/σ_{}", c, c);
  p.y.label = fmt::format("α_{}", c);
  const std::vector<double>* grid = nullptr;
  const std::vector<double>* gauss = nullptr;
  double amax = std::isfinite(reference) ? reference : 0;
  for (std::size_t k = 0; k < curves.size(); ++k) {
    const RunData& r = *curves[k].run;
    const RunData::Tail& t = run_tail(r, component, positive);
    if (r.mle_umin.empty() || t.mle_alpha_umin.empty()) continue;
    if (!grid) grid = &r.mle_umin, gauss = &r.mle_alpha_umin_gaussian;
    const std::size_t ng = r.mle_umin.size(), b = static_cast<std::size_t>(curves[k].bin - 1);
    Series s = paper_series(static_cast<int>(k), height);
    s.label = curves[k].label;
    s.name = p.y.label;
    for (std::size_t j = 0; j < ng; ++j) {
      s.x.push_back(r.mle_umin[j]);
      s.y.push_back(t.mle_alpha_umin[b * ng + j]);
      s.y_err.push_back(t.mle_alpha_umin_err[b * ng + j]);
      if (std::isfinite(s.y.back())) amax = std::max(amax, s.y.back());
    }
    p.series.push_back(std::move(s));
  }
  if (grid) {
    // The Gaussian's α climbs as u_min² + ...: drawn only up to the data's range, so the data
    // keep the axis.
    Series g = paper_reference("Gaussian (exact bin probabilities)", {0, 0, 0, 255}, height);
    for (std::size_t j = 0; j < grid->size(); ++j)
      if ((*gauss)[j] <= 1.5 * std::max(amax, 10.0)) {
        g.x.push_back((*grid)[j]);
        g.y.push_back((*gauss)[j]);
      }
    p.series.push_back(std::move(g));
    p.x.lo = std::floor(grid->front());
    p.x.hi = std::ceil(grid->back());
  }
  if (std::isfinite(reference)) {
    Series ref = paper_reference(reference_label, {120, 120, 120, 255}, height, true);
    ref.x = {grid ? std::floor(grid->front()) : 0.0, grid ? std::ceil(grid->back()) : 10.0};
    ref.y = {reference, reference};
    p.series.push_back(std::move(ref));
  }
  p.y.lo = 0;
  return p;
}

PlotSpec scalar_plot(const std::vector<ScalarSeries>& series, const std::string& x_label,
                     const std::string& y_label, bool log_y, int height) {
  PlotSpec p;
  p.style = PlotStyle::paper(height);
  p.x.label = x_label;
  p.y.label = y_label;
  if (log_y) p.y.scale = AxisScale::log10;
  for (std::size_t k = 0; k < series.size(); ++k) {
    Series s = paper_series(static_cast<int>(k), height);
    s.label = series[k].label;
    s.name = y_label;
    s.x = series[k].x;
    s.y = series[k].y;
    s.y_err = series[k].y_err;
    p.series.push_back(std::move(s));
  }
  if (series.size() < 2) p.legend = render::LegendPosition::none;
  return p;
}

}  // namespace gpf
