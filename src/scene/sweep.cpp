// Sweeps: a scene file's [sweep] lists expanded into points, each an ordinary Scene with one
// --set override per swept key, and the replicas of each point.
#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <limits>
#include <optional>
#include <sstream>

#include "scene/scene.hpp"
#include "scene/scene_reader.hpp"
#include "scene/scene_rules.hpp"

namespace gpf {
namespace scene_detail {
namespace {

// Folder names keep what is safe on every filesystem and in a shell without quoting.
std::string folder_safe(std::string_view s) {
  std::string out(s);
  for (char& c : out)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-' ||
          c == '+'))
      c = '_';
  return out;
}

// The key's name in folder names: without its section, unless another section has a key of
// the same name.
std::string short_key(const SectionSpec& section, const KeySpec& key) {
  for (const auto& s : schema::sections())
    if (&s != &section && find_key(s, key.key)) return full_key(section.name, key.key);
  return std::string(key.key);
}

bool same_value(const SweepValue& a, const SweepValue& b) {
  const auto number = [](const SweepValue& v) -> std::optional<double> {
    if (const auto* i = std::get_if<std::int64_t>(&v.value)) return double(*i);
    if (const auto* d = std::get_if<double>(&v.value)) return *d;
    return std::nullopt;
  };
  // 1 and 1.0 are the same point (the reader accepts an integer for a number).
  if (number(a) && number(b)) return *number(a) == *number(b);
  return a.value == b.value;
}

SweepValue sweep_value(const toml::node& node, std::string_view doc) {
  SweepValue v;
  v.toml = source_text(node, doc);
  if (v.toml.empty()) {
    std::ostringstream os;
    os << toml::node_view<const toml::node>{&node};
    v.toml = os.str();
  }
  if (const auto* s = node.as_string()) {
    v.value = s->get();
    v.folder = folder_safe(s->get());
  } else {
    if (const auto* i = node.as_integer())
      v.value = i->get();
    else if (const auto* f = node.as_floating_point())
      v.value = f->get();
    else if (const auto* b = node.as_boolean())
      v.value = b->get();
    v.folder = folder_safe(v.toml);
  }
  return v;
}

// Every point becomes run.replicas points of consecutive seeds. Each is the point's scene with
// system.seed = s and run.replicas = 1 (what its `gpf run` is given with --set), so that it is an
// ordinary run whose folder a sweep skips, resumes or refuses as any other point's.
void expand_replicas(Sweep& sweep) {
  const int replicas = sweep.points.front().scene.run.replicas;
  sweep.replicas = replicas;
  if (replicas <= 1) return;
  const std::uint64_t first = sweep.points.front().scene.engine.seed;
  if (first > std::uint64_t(std::numeric_limits<std::int64_t>::max()) - std::uint64_t(replicas))
    throw SceneError(fmt::format(
        "{}: system.seed = {} leaves no room for {} consecutive seeds; "
        "allowed: system.seed <= {}",
        sweep.path.string(), first, replicas, std::numeric_limits<std::int64_t>::max() - replicas));
  std::vector<SweepPoint> expanded;
  expanded.reserve(sweep.points.size() * std::size_t(replicas));
  for (const SweepPoint& base : sweep.points)
    for (int k = 0; k < replicas; ++k) {
      SweepPoint p = base;
      const std::uint64_t seed = base.scene.engine.seed + std::uint64_t(k);
      p.replica = k;
      p.replica_of = base.folder;
      p.folder = (base.folder.empty() ? "" : base.folder + "/") + fmt::format("seed={}", seed);
      for (const std::string& o :
           {fmt::format("system.seed={}", seed), std::string("run.replicas=1")})
        p.overrides.push_back(o), p.scene.overrides.push_back(o);
      p.scene.engine.seed = seed;
      p.scene.run.replicas = 1;
      expanded.push_back(std::move(p));
    }
  sweep.points = std::move(expanded);
}

// A [sweep] problem: "FILE: sweep."k": what" ("sweep."k" = [] is empty" reads as one phrase).
[[noreturn]] void fail(const std::string& where, const std::string& label,
                       const std::string& what) {
  throw SceneError(
      fmt::format("{}: {}{}{}", where, label, what.starts_with("=") ? " " : ": ", what));
}

// One swept key with its values, in file order.
struct Axis {
  std::string key, label, short_name;
  std::vector<SweepValue> values;
};

// The swept keys of [sweep], each checked: a known key that may be swept and is not also set
// with --set, and a non-empty list of distinct values.
std::vector<Axis> read_axes(const toml::table& file, const std::string& text,
                            const std::string& where, const std::vector<std::string>& overrides) {
  std::vector<Axis> axes;
  for (const auto& [key, node] : sweep_entries(file)) {
    const std::string label = fmt::format("sweep.\"{}\"", key);
    const auto dot = key.find('.');
    const std::string section_name = dot == std::string::npos ? "" : key.substr(0, dot);
    const std::string key_name = dot == std::string::npos ? key : key.substr(dot + 1);
    const SectionSpec* spec_section = find_section(section_name);
    if (!spec_section || section_name == kSweepSection)
      fail(where, label,
           unknown_section_message(section_name) +
               "; a swept key is written \"section.key\", e.g. \"collisions.e_n\"");
    const KeySpec* spec = find_key(*spec_section, key_name);
    if (!spec) fail(where, label, unknown_key_message(*spec_section, key_name));
    if (spec_section->name == "run" && spec->key == "replicas")
      fail(where, label,
           "the number of replicas cannot be swept: every point has the same; allowed: "
           "run.replicas in [run] or with --set");
    if (spec_section->name.empty() && spec->key == "name")
      fail(where, label,
           "name cannot be swept: all points share the sweep's name and are told apart by their "
           "folders; allowed: any key of [system], [collisions], [run], [stats], [output], "
           "[render], [movie]");
    for (const auto& o : overrides) {
      const auto eq = o.find('=');
      std::string set_key = o.substr(0, eq);
      set_key.erase(std::remove_if(set_key.begin(), set_key.end(),
                                   [](unsigned char c) { return std::isspace(c); }),
                    set_key.end());
      if (set_key == key)
        fail(where, label,
             fmt::format("is swept, so --set {} would replace the whole list; allowed: "
                         "edit the list in the file, or --set keys that are not swept",
                         o));
    }
    const std::string allowed =
        fmt::format("a non-empty list of distinct values, each {}", allowed_text(*spec));
    const toml::array* list = node->as_array();
    if (!list)
      fail(where, label,
           fmt::format("= {} is {}, not a list; allowed: {}, e.g. \"{}\" = [{}]",
                       value_text(*node, text), type_name(*node), allowed, key,
                       value_text(*node, text)));
    if (list->empty()) fail(where, label, fmt::format("= [] is empty; allowed: {}", allowed));
    Axis axis{key, label, short_key(*spec_section, *spec), {}};
    for (const toml::node& element : *list) {
      if (element.is_table() || element.is_array())
        fail(where, label,
             fmt::format("holds {} ({}); allowed: {}", type_name(element),
                         value_text(element, text), allowed));
      SweepValue v = sweep_value(element, text);
      for (const SweepValue& seen : axis.values)
        if (same_value(seen, v))
          fail(where, label,
               fmt::format("lists the value {} twice (as {} and {}); allowed: {}", seen.toml,
                           seen.toml, v.toml, allowed));
      axis.values.push_back(std::move(v));
    }
    axes.push_back(std::move(axis));
  }
  if (axes.empty())
    fail(where, "[sweep]",
         fmt::format("is empty; allowed: {}, or no [sweep] for a single run", kSweepAllowed));
  return axes;
}

// The points: the cartesian product of the axes, each a validated Scene.
void add_points(Sweep& sweep, const std::vector<Axis>& axes, const toml::table& file,
                const std::string& text, const std::vector<std::string>& overrides) {
  const std::filesystem::path& path = sweep.path;
  const std::string where = path.string();
  // The cartesian product as nested loops: the first key is the outermost, the last varies
  // fastest, so the points of fig1 come out in the order the paper's axis runs.
  std::size_t count = 1;
  for (const Axis& a : axes) {
    count *= a.values.size();
    if (count > 100000)
      fail(where, "[sweep]", "has more than 100000 points; allowed: at most 100000 points");
  }
  for (const Axis& a : axes) sweep.keys.push_back(a.key);
  std::vector<std::size_t> index(axes.size(), 0);
  for (std::size_t n = 0; n < count; ++n) {
    SweepPoint point;
    std::vector<LabelledOverride> labelled;
    for (std::size_t k = 0; k < axes.size(); ++k) {
      const SweepValue& v = axes[k].values[index[k]];
      point.parameters.emplace_back(axes[k].key, v);
      point.overrides.push_back(axes[k].key + "=" + v.toml);
      labelled.push_back({point.overrides.back(), axes[k].label});
      point.folder += (k ? "," : "") + axes[k].short_name + "=" + v.folder;
    }
    try {
      point.scene = build_scene(file, text, path, overrides, labelled);
    } catch (const SceneError& e) {
      // A rule between keys may fail for one combination only: say which.
      if (axes.size() == 1) throw;
      throw SceneError(fmt::format("{} (at the sweep point {})", e.what(), point.folder));
    }
    if (point.folder.size() > 200)
      fail(where, "[sweep]",
           fmt::format("gives the folder name {}..., longer than 200 characters; "
                       "allowed: shorter values",
                       point.folder.substr(0, 60)));
    for (const SweepPoint& p : sweep.points)
      if (p.folder == point.folder)
        fail(where, "[sweep]",
             fmt::format("gives two points the same folder {} (values that differ "
                         "only in characters replaced by '_'); allowed: values whose "
                         "letters, digits, '.', '_', '+', '-' differ",
                         point.folder));
    sweep.points.push_back(std::move(point));
    for (std::size_t k = axes.size(); k-- > 0;) {
      if (++index[k] < axes[k].values.size()) break;
      index[k] = 0;
    }
  }
}

// Replicas take consecutive seeds, so the seed is not swept beside them, and the runs are
// bounded as the points are.
void check_replicas(const Sweep& sweep) {
  const std::string where = sweep.path.string();
  if (sweep.points.front().scene.run.replicas > 1 &&
      std::find(sweep.keys.begin(), sweep.keys.end(), "system.seed") != sweep.keys.end())
    fail(where, "sweep.\"system.seed\"",
         fmt::format("cannot be swept with run.replicas = {}: the replicas take the seeds "
                     "system.seed, system.seed + 1, ... themselves; allowed: sweep system.seed "
                     "with run.replicas = 1, or give the first seed as system.seed",
                     sweep.points.front().scene.run.replicas));
  if (sweep.points.size() * std::size_t(sweep.points.front().scene.run.replicas) > 100000)
    fail(where, "[sweep]",
         fmt::format("has {} points with run.replicas = {}, more than 100000 runs; "
                     "allowed: at most 100000 points times replicas",
                     sweep.points.size(), sweep.points.front().scene.run.replicas));
}

}  // namespace
}  // namespace scene_detail

Sweep parse_sweep(const std::string& text, const std::filesystem::path& path,
                  const std::vector<std::string>& overrides) {
  using namespace scene_detail;
  const std::string where = path.string();
  const toml::table file = parse_toml(text, where);
  Sweep sweep;
  sweep.path = path;
  const toml::node* section = file.get(kSweepSection);
  if (!section) {  // a plain scene: one point, in the output directory itself
    SweepPoint point;
    point.scene = build_scene(file, text, path, overrides, {});
    sweep.name = point.scene.name;
    sweep.points.push_back(std::move(point));
    expand_replicas(sweep);
    return sweep;
  }
  if (!section->is_table())
    throw SceneError(fmt::format("{}: sweep = {} is {}; allowed: {}", where,
                                 value_text(*section, text), type_name(*section), kSweepAllowed));
  add_points(sweep, read_axes(file, text, where, overrides), file, text, overrides);
  sweep.name = sweep.points.front().scene.name;  // --set name= may have changed it
  check_replicas(sweep);
  expand_replicas(sweep);
  return sweep;
}

Sweep load_sweep(const std::filesystem::path& path, const std::vector<std::string>& overrides) {
  return parse_sweep(scene_detail::read_scene_text(path), path, overrides);
}

}  // namespace gpf
