#include "figures/sweep_figures.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>

#include "common/exit_status.hpp"
#include "figures/paper_figures.hpp"
#include "io/atomic_file.hpp"
#include "render/plot/plot_font.hpp"

namespace gpf::figures {

namespace {

using nlohmann::json;
namespace fs = std::filesystem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// How a swept or fixed key is written on a plot.
std::string key_symbol(const std::string& key) {
  if (key == "system.area_fraction") return "\u03bd";
  if (key == "collisions.e_n") return "e_n";
  if (key == "collisions.beta_w") return "\u03b2_w";
  if (key == "collisions.e_w") return "e_w";
  const auto dot = key.rfind('.');
  return dot == std::string::npos ? key : key.substr(dot + 1);
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// A scene value of a point from its summary.json ("collisions.beta_w" -> scene.collisions.beta_w).
double scene_value(const fs::path& summary, const std::string& key) {
  try {
    const json j = json::parse(read_text(summary));
    const auto dot = key.find('.');
    const json& v = j.at("scene").at(key.substr(0, dot)).at(key.substr(dot + 1));
    return v.is_number() ? v.get<double>() : kNaN;
  } catch (const std::exception&) {
    return kNaN;
  }
}

// DIR/index.json and its swept keys; throws std::runtime_error naming what is wrong.
json read_index(const fs::path& dir, std::vector<std::string>& keys) {
  const fs::path index_path = dir / "index.json";
  if (!fs::is_regular_file(index_path))
    throw std::runtime_error(index_path.string() +
                             ": no such file (not a gpf sweep directory; see gpf sweep)");
  try {
    json index = json::parse(read_text(index_path));
    keys = index.at("keys").get<std::vector<std::string>>();
    if (!index.at("points").is_array()) throw std::runtime_error("points is not a list");
    return index;
  } catch (const json::exception& e) {
    throw std::runtime_error(
        fmt::format("{}: not a gpf sweep index ({})", index_path.string(), e.what()));
  }
}

// The finished points (a partly finished sweep draws what it has), the others in missing. With
// replicas, a point is its replica group: the replicas' mean from combined.h5, with the replica
// errors as error bars.
std::vector<FigurePoint> load_points(const fs::path& dir, const json& index,
                                     const std::vector<std::string>& keys, json& missing) {
  const bool replicas = index.contains("replica_groups") && index["replica_groups"].is_array();
  const json& entries = replicas ? index["replica_groups"] : index.at("points");
  // A replica group is unsteady when any of its replicas is.
  std::set<std::string> unsteady_groups;
  if (replicas)
    for (const json& r : index.at("points"))
      if (r.contains("balances_steady") && r["balances_steady"] == false)
        unsteady_groups.insert(r.value("replica_of", ""));
  std::vector<FigurePoint> points;
  for (const json& p : entries) {
    FigurePoint pt;
    pt.value = kNaN;
    pt.folder = p.value("folder", "");
    pt.parameters = p.value("parameters", json::object());
    const fs::path file = dir / pt.folder / (replicas ? "combined.h5" : "run.h5");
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
  return points;
}

// The values that decide the figure and are not swept, from the first point's scene
// (combined.json holds it under the same key as summary.json); null where unknown.
json fixed_values(const fs::path& first_summary, const std::vector<std::string>& keys) {
  json fixed = json::object();
  for (const char* k : {"system.area_fraction", "collisions.e_n", "collisions.beta_w"}) {
    if (std::find(keys.begin(), keys.end(), k) != keys.end()) continue;
    const double v = scene_value(first_summary, k);
    fixed[k] = std::isfinite(v) ? json(v) : json(nullptr);
  }
  return fixed;
}

double fixed_number(const json& fixed, const char* key) {
  return fixed.contains(key) && fixed[key].is_number() ? fixed[key].get<double>() : kNaN;
}

}  // namespace

int draw_sweep_figures(const FiguresRequest& o) {
  json index, missing = json::array();
  std::vector<std::string> keys;
  try {
    index = read_index(o.dir, keys);
  } catch (const std::exception& e) {
    print_error(e.what());
    return kExitFailure;
  }
  const bool replicas = index.contains("replica_groups") && index["replica_groups"].is_array();
  const std::size_t entries = (replicas ? index["replica_groups"] : index.at("points")).size();
  const std::vector<FigurePoint> points = load_points(o.dir, index, keys, missing);
  if (points.empty()) {
    print_error(fmt::format("{}: none of the {} points has a finished {} yet; nothing drawn",
                            o.dir.string(), entries, replicas ? "combined.h5" : "run.h5"));
    return kExitFailure;
  }
  const json fixed = fixed_values(
      o.dir / points.front().folder / (replicas ? "combined.json" : "summary.json"), keys);
  const PaperFigure& figure = recognise_figure(
      {keys, fixed_number(fixed, "collisions.beta_w"), fixed_number(fixed, "collisions.e_n")});
  std::string fixed_text;
  for (auto it = fixed.begin(); it != fixed.end(); ++it)
    if (it.value().is_number())
      fixed_text +=
          (fixed_text.empty() ? "" : ", ") + key_symbol(it.key()) + " = " + value_text(it.value());

  // The font first: without it no directory is made either.
  const fs::path out = o.out.empty() ? o.dir / "figures" : o.out;
  try {
    render::PlotFont font;
    fs::create_directories(out);
  } catch (const fs::filesystem_error& e) {
    print_error(fmt::format("cannot create {}: {}", out.string(), e.what()));
    return kExitFailure;
  } catch (const std::exception& e) {
    print_error(e.what());
    return kExitFailure;
  }
  PanelWriter panels(out, o.width, o.height, o.format,
                     fmt::format("gpf figures {} (figure {})", o.dir.string(), figure.name),
                     o.quiet);
  try {
    figure.draw({points, fixed_text, panels, o.height});
  } catch (const std::exception& e) {
    print_error(e.what());
    return kExitFailure;
  }

  json used = json::array();
  std::set<std::string> commits;
  for (const FigurePoint& p : points) {
    used.push_back({{"folder", p.folder}, {"parameters", p.parameters}});
    commits.insert(p.run->commit);
  }
  const json result = {{"sweep", index.value("name", "")},
                       {"dir", o.dir.string()},
                       {"figure", figure.name},
                       {"keys", keys},
                       {"fixed", fixed},
                       {"points_used", used},
                       {"points_missing", missing},
                       // The builds that made the runs drawn (one, unless the sweep mixes them).
                       {"runs_commit", commits.size() == 1 ? json(*commits.begin())
                                                           : json(std::vector<std::string>(
                                                                 commits.begin(), commits.end()))},
                       {"panels", panels.index()}};
  try {
    write_file_atomically(out / "figures.json", result.dump(2) + "\n");
  } catch (const std::exception& e) {
    print_error(e.what());
    return kExitFailure;
  }
  if (!o.quiet)
    fmt::print("{}: {} panels of {} from {} of {} points\n", (out / "figures.json").string(),
               panels.index().size(), figure.name, points.size(), entries);
  return kExitOk;
}

}  // namespace gpf::figures
