#include "scene/scene.hpp"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <numbers>
#include <optional>
#include <sstream>
#include <string_view>

#include "engine/initial_state.hpp"

namespace gpf {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Smallest channel length and periodic width: below three diameters the minimum-image pair
// search of the engine is not meaningful.
constexpr double kMinLength = 3;
constexpr double kMinPeriodicWidth = 3;
constexpr size_t kMaxSceneBytes = 1 << 20;
// The table of a sweep's lists: not a section of scene keys, so not in known_sections().
constexpr std::string_view kSweepSection = "sweep";
constexpr std::string_view kSweepAllowed =
    "a section [sweep] of \"section.key\" = [value, ...], e.g. \"collisions.e_n\" = [0.9, 0.8]";

// ---- the table of known keys -------------------------------------------------------------
// Every key a scene may hold. The unknown-key check, the suggestions and the messages all come
// from here, so a new section ([stats], [output], ...) is one more entry plus the code that
// reads its values.

// real_or_auto: a number within the bounds, or the string "auto" ([run] warmup).
// range_or_auto: [lo, hi] of two finite numbers with lo < hi, or the string "auto" ([render]).
// pair: [lo, hi] of two finite numbers with lo < hi; bin_pair: [lo, hi] of integers
// 1 <= lo <= hi <= stats.bins; panels: an array of tables ([[render.panels]]).
enum class Kind {
  integer,
  real,
  string,
  boolean,
  real_or_auto,
  range_or_auto,
  pair,
  bin_pair,
  panels
};

struct Bounds {
  double lo = -kInf, hi = kInf;
  bool lo_open = false, hi_open = false;
  bool contains(double v) const {
    if (std::isnan(v)) return false;
    const bool above = lo_open ? v > lo : v >= lo;
    const bool below = hi_open ? v < hi : v <= hi;
    return above && below;
  }
};

struct KeySpec {
  std::string_view key;
  Kind kind;
  Bounds bounds{};
  // Replaces the text generated from the bounds where the rule is not an interval.
  std::string_view allowed_text{};
};

struct SectionSpec {
  std::string_view name;  // "" for the top level
  std::vector<KeySpec> keys;
};

// [lo, inf), (lo, inf), (lo, hi], (lo, hi), [lo, hi]
constexpr Bounds at_least(double lo) {
  return {lo, kInf, false, false};
}
constexpr Bounds above(double lo) {
  return {lo, kInf, true, false};
}
constexpr Bounds half_open(double lo, double hi) {
  return {lo, hi, true, false};
}
constexpr Bounds open(double lo, double hi) {
  return {lo, hi, true, true};
}
constexpr Bounds closed(double lo, double hi) {
  return {lo, hi, false, false};
}

constexpr std::string_view kMeanNames =
    "\"bin_instantaneous\", \"bin_time_averaged\" or \"channel_instantaneous\"";
constexpr std::string_view kColorByNames = "\"ux\", \"uy\", \"speed\", \"cx\" or \"density\"";
constexpr std::string_view kColormapNames = "\"auto\", \"viridis\" or \"coolwarm\"";
constexpr std::string_view kGlNames = "\"auto\", \"osmesa\" or \"egl\"";
constexpr std::string_view kPresetNames =
    "\"ultrafast\", \"superfast\", \"veryfast\", \"faster\", \"fast\", \"medium\", \"slow\", "
    "\"slower\", \"veryslow\"";
constexpr std::string_view kRenderRangeText =
    "\"auto\" or [lo, hi] with finite numbers lo < hi, e.g. range = [-0.5, 0.5]";
constexpr std::string_view kSpacetimeRangeText =
    "\"auto\" or [lo, hi] with finite numbers lo < hi, e.g. spacetime_range = [0.3, 0.9]";
constexpr std::string_view kCameraNames = "\"channel\", \"window\" or \"wall\"";
constexpr std::string_view kWallNames = "\"bottom\" or \"top\"";
constexpr std::string_view kBinPairText =
    "[lo, hi], integers 1 <= lo <= hi <= stats.bins, e.g. [9, 10]";
constexpr std::string_view kXRangeText =
    "[x0, x1] in d with finite x0 < x1 and x1 - x0 <= the channel length, e.g. [0, 40]";
constexpr std::string_view kPanelKinds = "\"pdf_ux\", \"pdf_uy\", \"Ux\", \"T\" or \"nu\"";
constexpr std::string_view kPanelsText =
    "an array of tables {kind = \"pdf_ux\" | \"pdf_uy\" | \"Ux\" | \"T\" | \"nu\", bins = [...] "
    "(pdf panels only), at = [x, y, w, h] (optional, fractions of the frame)}, e.g. "
    "panels = [{kind = \"pdf_ux\", bins = [1, 9]}, {kind = \"Ux\"}]";
constexpr std::string_view kCxRangeText =
    "cx_min = cx_max = 0 (automatic range) or cx_min < cx_max";

const std::vector<SectionSpec>& known_sections() {
  static const std::vector<SectionSpec> sections = {
      {"",
       {{"name",
         Kind::string,
         {},
         "a non-empty string of letters, digits, '.', '_' and '-' (not only dots), "
         "e.g. name = \"plug-formation\""}}},
      {"system",
       {{"particles", Kind::integer, closed(1, std::numeric_limits<int>::max())},
        {"width", Kind::real, above(1)},
        {"area_fraction", Kind::real, open(0, kClosePacking)},
        {"boundary_y", Kind::string, {}, "\"walls\" or \"periodic\""},
        {"gravity", Kind::real, at_least(0)},
        {"seed", Kind::integer, at_least(0)},
        {"temperature", Kind::real, above(0)},
        {"cell_size", Kind::real, at_least(0), "cell_size = 0 (automatic) or cell_size >= 1"}}},
      {"collisions",
       {{"e_n", Kind::real, half_open(0, 1)},
        {"e_w", Kind::real, half_open(0, 1)},
        {"beta_w", Kind::real, closed(0, 1)},
        {"tc", Kind::real, at_least(0)}}},
      {"run",
       {{"warmup", Kind::real_or_auto, at_least(0)},
        {"warmup_max", Kind::real, above(0)},
        {"steady_window", Kind::real, above(0)},
        {"sample", Kind::real, above(0)},
        {"sample_every", Kind::real, at_least(0), "sample_every = 0 (automatic) or > 0"}}},
      {"stats",
       {{"bins", Kind::integer, closed(1, 1000)},
        {"mean", Kind::string, {}, kMeanNames},
        {"u_hist_bins", Kind::integer, closed(3, 10001)},
        {"u_hist_max", Kind::real, above(0)},
        {"cx_hist_bins", Kind::integer, closed(3, 100001)},
        {"cx_min", Kind::real, {}, kCxRangeText},
        {"cx_max", Kind::real, {}, kCxRangeText},
        {"pair_range", Kind::real, above(0)},
        {"pair_resolution", Kind::real, above(0), "0 < pair_resolution < pair_range"},
        {"blocks", Kind::integer, closed(2, 10000)}}},
      {"output",
       {{"trajectory_every", Kind::real, at_least(0), "trajectory_every >= 0 (0 = no trajectory)"},
        {"checkpoint_every", Kind::real, at_least(0),
         "checkpoint_every >= 0 (0 = no checkpoints)"}}},
      {"render",
       {{"every", Kind::real, at_least(0), "every >= 0 (0 = no frames)"},
        {"frames", Kind::boolean, {}, "true or false"},
        {"width", Kind::integer, closed(16, 8192)},
        {"height", Kind::integer, closed(16, 8192)},
        {"color_by", Kind::string, {}, kColorByNames},
        {"colormap", Kind::string, {}, kColormapNames},
        {"range", Kind::range_or_auto, {}, kRenderRangeText},
        {"gl", Kind::string, {}, kGlNames},
        {"camera", Kind::string, {}, kCameraNames},
        {"x_range", Kind::pair, {}, kXRangeText},
        {"wall", Kind::string, {}, kWallNames},
        {"wall_depth", Kind::real, above(0), "0 < wall_depth <= system.width"},
        {"comoving", Kind::boolean, {}, "true or false"},
        {"comoving_bins", Kind::bin_pair, {}, kBinPairText},
        {"bin_lines", Kind::boolean, {}, "true or false"},
        {"bin_numbers", Kind::boolean, {}, "true or false"},
        {"spacetime", Kind::boolean, {}, "true or false; true needs render.every > 0"},
        {"spacetime_bins", Kind::bin_pair, {}, kBinPairText},
        {"spacetime_range", Kind::range_or_auto, {}, kSpacetimeRangeText},
        {"spacetime_columns", Kind::integer, closed(0, 10000),
         "an integer, 0 (one column per d, at most 4096) or 2 <= spacetime_columns <= 10000"},
        {"window", Kind::integer, closed(1, 100000)},
        {"panels", Kind::panels, {}, kPanelsText}}},
      {"movie",
       {{"enabled", Kind::boolean, {}, "true or false"},
        {"fps", Kind::integer, closed(1, 240)},
        {"crf", Kind::integer, closed(0, 51)},
        {"preset", Kind::string, {}, kPresetNames}}},
  };
  return sections;
}

const SectionSpec* find_section(std::string_view name) {
  for (const auto& s : known_sections())
    if (s.name == name) return &s;
  return nullptr;
}

const KeySpec* find_key(const SectionSpec& section, std::string_view key) {
  for (const auto& k : section.keys)
    if (k.key == key) return &k;
  return nullptr;
}

std::string full_key(std::string_view section, std::string_view key) {
  return section.empty() ? std::string(key) : fmt::format("{}.{}", section, key);
}

std::string format_number(double v) {
  if (v == std::floor(v) && std::fabs(v) < 1e15) return fmt::format("{}", std::int64_t(v));
  return fmt::format("{}", v);
}

std::string allowed_text(const KeySpec& spec) {
  if (!spec.allowed_text.empty()) return std::string(spec.allowed_text);
  const Bounds& b = spec.bounds;
  const std::string_view k = spec.key;
  std::string range;
  if (spec.kind == Kind::real_or_auto) {
    // The bound on the number, without the key: "a number >= 0 or \"auto\"".
    if (b.hi == kInf)
      range = fmt::format("{} {}", b.lo_open ? ">" : ">=", format_number(b.lo));
    else
      range = fmt::format("in {}{}, {}{}", b.lo_open ? "(" : "[", format_number(b.lo),
                          format_number(b.hi), b.hi_open ? ")" : "]");
    return fmt::format("a number {} or \"auto\"", range);
  }
  if (b.hi == kInf)
    range = fmt::format("{} {} {}", k, b.lo_open ? ">" : ">=", format_number(b.lo));
  else
    range = fmt::format("{} {} {} {} {}", format_number(b.lo), b.lo_open ? "<" : "<=", k,
                        b.hi_open ? "<" : "<=", format_number(b.hi));
  return spec.kind == Kind::integer ? "an integer, " + range : range;
}

// ---- suggestions -----------------------------------------------------------------------------

// Optimal string alignment distance, case-insensitive: a swapped pair of letters counts once,
// which is the most common typo in key names.
int edit_distance(std::string_view a, std::string_view b) {
  const size_t n = a.size(), m = b.size();
  std::vector<std::vector<int>> d(n + 1, std::vector<int>(m + 1));
  for (size_t i = 0; i <= n; ++i) d[i][0] = int(i);
  for (size_t j = 0; j <= m; ++j) d[0][j] = int(j);
  auto lower = [](char c) { return char(std::tolower(static_cast<unsigned char>(c))); };
  for (size_t i = 1; i <= n; ++i)
    for (size_t j = 1; j <= m; ++j) {
      const int cost = lower(a[i - 1]) == lower(b[j - 1]) ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && lower(a[i - 1]) == lower(b[j - 2]) &&
          lower(a[i - 2]) == lower(b[j - 1]))
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[n][m];
}

// The closest candidate if it is close enough to be a plausible typo.
std::optional<std::string_view> closest(std::string_view word,
                                        const std::vector<std::string_view>& candidates) {
  const int limit = word.size() <= 4 ? 1 : 2;
  std::optional<std::string_view> best;
  int best_distance = limit + 1;
  for (auto c : candidates) {
    const int dist = edit_distance(word, c);
    if (dist < best_distance) best_distance = dist, best = c;
  }
  return best;
}

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (size_t i = 0; i < items.size(); ++i) out += (i ? ", " : "") + items[i];
  return out;
}

std::string allowed_keys_text(const SectionSpec& section) {
  std::vector<std::string> keys;
  for (const auto& k : section.keys) keys.emplace_back(k.key);
  if (section.name.empty()) {
    for (const auto& s : known_sections())
      if (!s.name.empty()) keys.push_back(fmt::format("[{}]", s.name));
    keys.push_back(fmt::format("[{}]", kSweepSection));
    return "allowed at the top level: " + join(keys);
  }
  return fmt::format("allowed keys in [{}]: {}", section.name, join(keys));
}

std::string allowed_sections_text() {
  std::vector<std::string> names;
  for (const auto& s : known_sections())
    if (!s.name.empty()) names.push_back(fmt::format("[{}]", s.name));
  names.push_back(fmt::format("[{}]", kSweepSection));
  return "allowed sections: " + join(names);
}

// "did you mean ...?" for a key not found in `section`: the same name in another section first
// (a key put under the wrong header), then a near miss within the section.
std::string suggestion_for_key(const SectionSpec& section, std::string_view key) {
  for (const auto& s : known_sections())
    if (&s != &section && find_key(s, key)) {
      if (s.name.empty()) return fmt::format(" ({} belongs at the top level)", key);
      return fmt::format(" (did you mean {}? {} belongs in [{}])", full_key(s.name, key), key,
                         s.name);
    }
  std::vector<std::string_view> candidates;
  for (const auto& k : section.keys) candidates.push_back(k.key);
  if (auto c = closest(key, candidates))
    return fmt::format(" (did you mean {}?)", full_key(section.name, *c));
  return "";
}

std::string unknown_key_message(const SectionSpec& section, std::string_view key) {
  return fmt::format("unknown key {}{}; {}", full_key(section.name, key),
                     suggestion_for_key(section, key), allowed_keys_text(section));
}

std::string unknown_section_message(std::string_view name) {
  std::vector<std::string_view> candidates;
  for (const auto& s : known_sections())
    if (!s.name.empty()) candidates.push_back(s.name);
  candidates.push_back(kSweepSection);
  std::string hint;
  if (auto c = closest(name, candidates)) hint = fmt::format(" (did you mean [{}]?)", *c);
  return fmt::format("unknown section [{}]{}; {}", name, hint, allowed_sections_text());
}

// A TOML integer or float as a double; nullopt for any other value.
std::optional<double> number_of(const toml::node& node) {
  if (const auto* i = node.as_integer()) return double(i->get());
  if (const auto* fp = node.as_floating_point()) return fp->get();
  return std::nullopt;
}

// ---- describing values -----------------------------------------------------------------------

std::string type_name(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a floating-point number";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::date:
      return "a date";
    case toml::node_type::time:
      return "a time";
    case toml::node_type::date_time:
      return "a date-time";
    default:
      return "nothing";
  }
}

// The characters of a one-line value in the document it was parsed from ("" if not available):
// users recognise what they typed, where a re-printed 0.95 would read 0.94999999999999996.
std::string source_text(const toml::node& node, std::string_view doc) {
  const toml::source_region& r = node.source();
  if (r.begin.line == 0 || r.end.line != r.begin.line || r.end.column <= r.begin.column) return {};
  size_t start = 0;
  for (toml::source_index line = 1; line < r.begin.line; ++line) {
    start = doc.find('\n', start);
    if (start == std::string_view::npos) return {};
    ++start;
  }
  std::string_view line = doc.substr(start, doc.find('\n', start) - start);
  // Columns count code points; only for plain ASCII lines are they byte offsets.
  if (std::any_of(line.begin(), line.end(),
                  [](char c) { return static_cast<unsigned char>(c) >= 0x80; }))
    return {};
  if (r.end.column - 1 > line.size()) return {};
  return std::string(line.substr(r.begin.column - 1, r.end.column - r.begin.column));
}

// The value as written, on one line and short enough for a message.
std::string value_text(const toml::node& node, std::string_view doc) {
  std::string s = source_text(node, doc);
  if (s.empty()) {
    std::ostringstream os;
    os << toml::node_view<const toml::node>{&node};
    s = os.str();
  }
  std::replace(s.begin(), s.end(), '\n', ' ');
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

bool is_bare_word(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-' ||
           c == '+';
  });
}

bool is_valid_name(std::string_view s) {
  if (s.empty() || std::all_of(s.begin(), s.end(), [](char c) { return c == '.'; })) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-';
  });
}

// ---- overrides -------------------------------------------------------------------------------

struct Override {
  std::string argument;  // as given, for messages
  // How messages name the value: "" for a --set ("collisions.e_n = 2 (from --set)"), else the
  // place it came from, e.g. sweep."collisions.e_n" for a point of a sweep.
  std::string label;
  const SectionSpec* section;
  const KeySpec* key;
  std::string doc;     // what was parsed, for quoting the value back
  toml::table holder;  // owns the parsed value, under "v"
  const toml::node& value() const { return *holder.get("v"); }
};

// ---- reading a scene -------------------------------------------------------------------------

class SceneReader {
 public:
  SceneReader(const toml::table& file, std::string_view text, std::string where)
      : file_(file), text_(text), where_(std::move(where)) {}

  [[noreturn]] void fail(const std::string& message) const {
    throw SceneError(fmt::format("{}: {}", where_, message));
  }

  void add_override(const std::string& argument, const std::string& label = {}) {
    const auto fail_here = [&](const std::string& what) {
      fail(label.empty() ? fmt::format("--set {}: {}", argument, what)
                         : fmt::format("{}: {}", label, what));
    };
    const auto eq = argument.find('=');
    if (eq == std::string::npos || trim(argument.substr(0, eq)).empty())
      fail_here("expected section.key=value, e.g. --set collisions.e_n=0.9");
    const std::string path = trim(argument.substr(0, eq));
    const std::string text = trim(argument.substr(eq + 1));
    const auto dot = path.find('.');
    const std::string section_name = dot == std::string::npos ? "" : path.substr(0, dot);
    const std::string key_name = dot == std::string::npos ? path : path.substr(dot + 1);

    if (section_name == kSweepSection)
      fail_here("[sweep] lists cannot be set with --set; edit the scene file");
    const SectionSpec* section = find_section(section_name);
    if (!section) fail_here(unknown_section_message(section_name));
    if (section_name.empty() && !key_name.empty() && find_section(key_name))
      fail_here(fmt::format("[{}] is a section; set its keys one at a time, e.g. --set {}.{}=...",
                            key_name, key_name, find_section(key_name)->keys.front().key));
    const KeySpec* key = find_key(*section, key_name);
    if (!key) fail_here(unknown_key_message(*section, key_name));
    if (text.find_first_of("\r\n") != std::string::npos) fail_here("the value must be on one line");

    // A bare word is a string when a string is expected (--set name=1e5 is the name "1e5"), and
    // whenever it is not valid TOML (--set system.boundary_y=periodic). Its characters need no
    // escaping inside a basic string.
    const bool bare = is_bare_word(text);
    const std::string as_string = "v = \"" + text + "\"";
    Override o{argument,
               label,
               section,
               key,
               bare && key->kind == Kind::string ? as_string : "v = " + text,
               {}};
    try {
      o.holder = toml::parse(std::string_view(o.doc), std::string_view("--set"));
    } catch (const toml::parse_error& e) {
      if (!bare)
        fail_here(fmt::format("cannot read '{}' as a TOML value ({}); allowed: {}", text,
                              e.description(), allowed_text(*key)));
      o.doc = as_string;
      o.holder = toml::parse(std::string_view(o.doc), std::string_view("--set"));
    }
    if (o.holder.size() != 1 || !o.holder.get("v"))
      fail_here("expected one value after '=', e.g. --set collisions.e_n=0.9");
    overrides_.push_back(std::move(o));
  }

  // Unknown sections and keys, and sections that are not tables.
  void check_layout() const {
    const SectionSpec& top = *find_section("");
    for (auto&& [k, node] : file_) {
      const std::string_view name = k.str();
      if (name == kSweepSection) {
        // Its contents are checked by parse_sweep; a plain `gpf run` only needs the key names.
        if (!node.is_table())
          fail(fmt::format("{} = {} is {}; allowed: {}", name, value_text(node, text_),
                           type_name(node), kSweepAllowed));
        continue;
      }
      if (const SectionSpec* section = !name.empty() ? find_section(name) : nullptr) {
        const toml::table* table = node.as_table();
        if (!table)
          fail(fmt::format("{} = {} is {}; allowed: a section [{}]; {}", name,
                           value_text(node, text_), type_name(node), name,
                           allowed_keys_text(*section)));
        for (auto&& [kk, _] : *table)
          if (!find_key(*section, kk.str())) fail(unknown_key_message(*section, kk.str()));
      } else if (!find_key(top, name)) {
        if (node.is_table()) fail(unknown_section_message(name));
        fail(unknown_key_message(top, name));
      }
    }
  }

  std::optional<std::int64_t> integer(std::string_view section, std::string_view key) const {
    const Found f = lookup(section, key, Kind::integer);
    if (!f.node) return std::nullopt;
    const auto* v = f.node->as_integer();
    if (!v) wrong_type(f);
    const std::int64_t x = v->get();
    if (!f.spec->bounds.contains(double(x))) out_of_range(f);
    return x;
  }

  std::optional<double> real(std::string_view section, std::string_view key) const {
    const Found f = lookup(section, key, Kind::real);
    if (!f.node) return std::nullopt;
    const std::optional<double> number = number_of(*f.node);
    if (!number) wrong_type(f);
    const double x = *number;
    if (!std::isfinite(x) || !f.spec->bounds.contains(x)) out_of_range(f);
    return x;
  }

  // A number within the bounds, or the string "auto".
  struct RealOrAuto {
    bool is_auto = false;
    double value = 0;
  };
  std::optional<RealOrAuto> real_or_auto(std::string_view section, std::string_view key) const {
    const Found f = lookup(section, key, Kind::real_or_auto);
    if (!f.node) return std::nullopt;
    if (const auto* s = f.node->as_string()) {
      if (s->get() == "auto") return RealOrAuto{true, 0};
      fail(fmt::format("{} = {} is neither a number nor \"auto\"; allowed: {}", f.key(), f.shown(),
                       allowed_text(*f.spec)));
    }
    const std::optional<double> number = number_of(*f.node);
    if (!number) wrong_type(f);
    const double x = *number;
    if (!std::isfinite(x) || !f.spec->bounds.contains(x)) out_of_range(f);
    return RealOrAuto{false, x};
  }

  // [lo, hi] with lo < hi, or the string "auto".
  struct RangeOrAuto {
    bool is_auto = false;
    double lo = 0, hi = 0;
  };
  std::optional<RangeOrAuto> range_or_auto(std::string_view section, std::string_view key) const {
    const Found f = lookup(section, key, Kind::range_or_auto);
    if (!f.node) return std::nullopt;
    const auto bad = [&](const std::string& problem) {
      fail(fmt::format("{} = {} {}; allowed: {}", f.key(), f.shown(), problem,
                       allowed_text(*f.spec)));
    };
    if (const auto* s = f.node->as_string()) {
      if (s->get() == "auto") return RangeOrAuto{true, 0, 0};
      bad("is neither [lo, hi] nor \"auto\"");
    }
    const auto [lo, hi] = increasing_pair(f, bad, "lo must be below hi");
    return RangeOrAuto{false, lo, hi};
  }

  // The two finite, increasing numbers of an array value; `bad` reports a problem and throws.
  template <class F, class Bad>  // F: Found, declared further down
  std::pair<double, double> increasing_pair(const F& f, const Bad& bad, const char* order) const {
    const auto* list = f.node->as_array();
    if (!list) wrong_type(f);
    if (list->size() != 2) bad(fmt::format("has {} elements, not 2", list->size()));
    double v[2] = {0, 0};
    for (std::size_t i = 0; i < 2; ++i) {
      const toml::node& n = *list->get(i);
      const std::optional<double> number = number_of(n);
      if (!number) bad(fmt::format("holds {}, not a number", type_name(n)));
      v[i] = *number;
      if (!std::isfinite(v[i])) bad("holds a value that is not finite");
    }
    if (!(v[0] < v[1])) bad(fmt::format("is not increasing ({})", order));
    return {v[0], v[1]};
  }

  // [lo, hi] of two finite numbers, lo < hi.
  std::optional<std::pair<double, double>> pair(std::string_view section,
                                                std::string_view key) const {
    const Found f = lookup(section, key, Kind::pair);
    if (!f.node) return std::nullopt;
    const auto bad = [&](const std::string& problem) {
      fail(fmt::format("{} = {} {}; allowed: {}", f.key(), f.shown(), problem,
                       allowed_text(*f.spec)));
    };
    return increasing_pair(f, bad, "x0 must be below x1");
  }

  // [lo, hi] of integers 1 <= lo <= hi <= bins.
  std::optional<std::pair<int, int>> bin_pair(std::string_view section, std::string_view key,
                                              int bins) const {
    const Found f = lookup(section, key, Kind::bin_pair);
    if (!f.node) return std::nullopt;
    const auto bad = [&](const std::string& problem) {
      fail(fmt::format("{} = {} {}; allowed: {} (stats.bins = {})", f.key(), f.shown(), problem,
                       allowed_text(*f.spec), bins));
    };
    const auto* list = f.node->as_array();
    if (!list) wrong_type(f);
    if (list->size() != 2) bad(fmt::format("has {} elements, not 2", list->size()));
    std::int64_t v[2] = {0, 0};
    for (std::size_t i = 0; i < 2; ++i) {
      const auto* in = list->get(i)->as_integer();
      if (!in) bad(fmt::format("holds {}, not an integer", type_name(*list->get(i))));
      v[i] = in->get();
    }
    if (v[0] < 1 || v[1] > bins || v[0] > v[1]) bad("is not a band of bins");
    return std::pair(int(v[0]), int(v[1]));
  }

  // The overlay panels: an array of tables, each checked key by key.
  std::optional<std::vector<PanelSettings>> panels(std::string_view section, std::string_view key,
                                                   int bins) const {
    const Found f = lookup(section, key, Kind::panels);
    if (!f.node) return std::nullopt;
    const auto* list = f.node->as_array();
    if (!list) wrong_type(f);
    std::vector<PanelSettings> out;
    for (std::size_t i = 0; i < list->size(); ++i) {
      const std::string name = fmt::format("{}[{}]", f.key(), i);
      const auto bad = [&](const std::string& what, std::string_view allowed) {
        fail(fmt::format("{}{} {}; allowed: {}", name, f.origin, what, allowed));
      };
      const toml::table* t = list->get(i)->as_table();
      if (!t) bad(fmt::format("is {}, not a table", type_name(*list->get(i))), kPanelsText);
      for (auto&& [k, node] : *t)
        if (k.str() != "kind" && k.str() != "bins" && k.str() != "at")
          bad(fmt::format("has the unknown key {}", k.str()), "keys kind, bins, at");
      PanelSettings p;
      const auto* kind = t->get_as<std::string>("kind");
      if (!kind) bad("has no kind (a string)", kPanelKinds);
      p.kind = kind->get();
      const bool pdf = p.kind == "pdf_ux" || p.kind == "pdf_uy";
      if (!pdf && p.kind != "Ux" && p.kind != "T" && p.kind != "nu")
        bad(fmt::format("has kind = \"{}\", not a panel kind", p.kind), kPanelKinds);
      const std::string bins_allowed =
          fmt::format("bins = [b, ...], 1 to 6 distinct integers 1 <= b <= stats.bins = {}", bins);
      if (const toml::node* b = t->get("bins")) {
        if (!pdf)
          bad(fmt::format("has bins, but a {} profile spans all bins", p.kind),
              "bins only with kind = \"pdf_ux\" or \"pdf_uy\"");
        const auto* arr = b->as_array();
        if (!arr || arr->empty() || arr->size() > 6)
          bad("has bins that are not a list of 1 to 6 bins", bins_allowed);
        for (const toml::node& e : *arr) {
          const auto* v = e.as_integer();
          if (!v || v->get() < 1 || v->get() > bins)
            bad(fmt::format("has bins = {}", value_text(*b, f.doc)), bins_allowed);
          if (std::find(p.bins.begin(), p.bins.end(), int(v->get())) != p.bins.end())
            bad(fmt::format("lists bin {} twice", v->get()), bins_allowed);
          p.bins.push_back(int(v->get()));
        }
      } else if (pdf) {
        bad("has no bins", bins_allowed);
      }
      if (const toml::node* a = t->get("at")) {
        constexpr std::string_view at_allowed =
            "at = [x, y, w, h]: fractions of the frame from its top-left corner, x, y >= 0, "
            "w, h >= 0.05, x + w <= 1, y + h <= 1";
        const auto* arr = a->as_array();
        if (!arr || arr->size() != 4) bad("has an at that is not [x, y, w, h]", at_allowed);
        for (std::size_t j = 0; j < 4; ++j) {
          const std::optional<double> number = number_of(*arr->get(j));
          if (!number) bad(fmt::format("has at = {}", value_text(*a, f.doc)), at_allowed);
          p.at[j] = *number;
        }
        if (!(p.at[0] >= 0 && p.at[1] >= 0 && p.at[2] >= 0.05 && p.at[3] >= 0.05 &&
              p.at[0] + p.at[2] <= 1 + 1e-9 && p.at[1] + p.at[3] <= 1 + 1e-9))
          bad(fmt::format("has at = {}", value_text(*a, f.doc)), at_allowed);
        p.at_auto = false;
      }
      out.push_back(std::move(p));
    }
    return out;
  }

  std::optional<bool> boolean(std::string_view section, std::string_view key) const {
    const Found f = lookup(section, key, Kind::boolean);
    if (!f.node) return std::nullopt;
    const auto* v = f.node->as_boolean();
    if (!v) wrong_type(f);
    return v->get();
  }

  std::optional<std::string> string(std::string_view section, std::string_view key) const {
    const Found f = lookup(section, key, Kind::string);
    if (!f.node) return std::nullopt;
    const auto* v = f.node->as_string();
    if (!v) wrong_type(f);
    return v->get();
  }

  // For rules beyond a single range: the named key, its value and what would be allowed.
  [[noreturn]] void reject(std::string_view section, std::string_view key,
                           const std::string& problem, const std::string& allowed) const {
    const Found f = lookup(section, key, spec_of(section, key)->kind);
    const std::string shown = f.node ? " = " + f.shown() : "";
    fail(fmt::format("{}{} {}; allowed: {}", f.key(), shown, problem, allowed));
  }

  [[noreturn]] void missing(std::string_view section, std::string_view key) const {
    const KeySpec* spec = spec_of(section, key);
    fail(fmt::format("{} is missing; allowed: {}", full_key(section, key), allowed_text(*spec)));
  }

 private:
  struct Found {
    const toml::node* node;
    const KeySpec* spec;
    std::string_view section;
    std::string origin;    // " (from --set)" or ""
    std::string_view doc;  // the text the value was parsed from
    std::string label;     // replaces the key's name in messages (a sweep's list), or ""
    std::string shown() const { return value_text(*node, doc) + origin; }
    std::string key() const { return label.empty() ? full_key(section, spec->key) : label; }
  };

  static std::string trim(std::string s) {
    const auto not_space = [](unsigned char c) { return !std::isspace(c); };
    s.erase(s.begin(), std::find_if(s.begin(), s.end(), not_space));
    s.erase(std::find_if(s.rbegin(), s.rend(), not_space).base(), s.end());
    return s;
  }

  static const KeySpec* spec_of(std::string_view section, std::string_view key) {
    const SectionSpec* s = find_section(section);
    const KeySpec* k = s ? find_key(*s, key) : nullptr;
    // Reading a key missing from the table is a programming error: the table is the contract.
    if (!k) throw std::logic_error("scene key not in the table: " + full_key(section, key));
    return k;
  }

  Found lookup(std::string_view section, std::string_view key, Kind kind) const {
    const KeySpec* spec = spec_of(section, key);
    if (spec->kind != kind) throw std::logic_error("scene key read as the wrong kind");
    // The last --set of a key wins, as the command line is read left to right.
    for (auto it = overrides_.rbegin(); it != overrides_.rend(); ++it)
      if (it->key == spec)
        return {&it->value(), spec,     section, it->label.empty() ? " (from --set)" : "",
                it->doc,      it->label};
    const toml::node* node = nullptr;
    if (section.empty()) {
      node = file_.get(key);
    } else if (const toml::table* t = file_.get_as<toml::table>(section)) {
      node = t->get(key);
    }
    return {node, spec, section, "", text_, ""};
  }

  [[noreturn]] void wrong_type(const Found& f) const {
    const std::string allowed =
        f.spec->kind == Kind::real ? "a number, " + allowed_text(*f.spec) : allowed_text(*f.spec);
    fail(fmt::format("{} = {} has the wrong type ({}); allowed: {}", f.key(), f.shown(),
                     type_name(*f.node), allowed));
  }

  [[noreturn]] void out_of_range(const Found& f) const {
    fail(fmt::format("{} = {} is out of range; allowed: {}", f.key(), f.shown(),
                     allowed_text(*f.spec)));
  }

  const toml::table& file_;
  std::string_view text_;
  std::string where_;
  std::vector<Override> overrides_;
};

double channel_length(int particles, double area_fraction, double width) {
  return std::numbers::pi * particles / (4 * area_fraction * width);
}

// Packing beyond what the initial lattice can hold: the engine knows the lattice, so ask it,
// and find the largest area fraction it can place (capacity falls as nu shortens the channel).
void check_packing(const SceneReader& reader, const EngineConfig& engine, double area_fraction) {
  auto capacity_at = [&](double nu) {
    EngineConfig c = engine;
    c.length = channel_length(engine.particles, nu, engine.width);
    return lattice_capacity(c);
  };
  int capacity;
  try {
    capacity = lattice_capacity(engine);
  } catch (const std::exception& e) {
    reader.reject("system", "area_fraction",
                  fmt::format("gives a channel the engine cannot fill ({})", e.what()),
                  "a smaller area_fraction");
  }
  if (capacity >= engine.particles) return;
  // Bisection for the largest nu whose lattice holds N disks; lo always fits.
  double lo = 0, hi = area_fraction;
  try {
    lo = std::min(area_fraction, 1e-6);
    if (capacity_at(lo) < engine.particles) lo = 0;
    for (int iter = 0; iter < 60 && lo > 0; ++iter) {
      const double mid = 0.5 * (lo + hi);
      if (capacity_at(mid) >= engine.particles)
        lo = mid;
      else
        hi = mid;
    }
  } catch (const std::exception&) {
    lo = 0;
  }
  // Rounded down to 4 digits so that the suggested value itself can be placed.
  const double shown = std::floor(lo * 1e4) / 1e4;
  const std::string limit =
      shown > 0 ? fmt::format("area_fraction <= {} for particles = {}, width = {}, {}", shown,
                              engine.particles, format_number(engine.width),
                              engine.boundary_y == BoundaryY::walls ? "walls" : "periodic")
                : "a wider or shorter channel";
  reader.reject("system", "area_fraction",
                fmt::format("packs the disks too densely: the initial lattice holds only {} of "
                            "the {} disks in the {:.4g} x {:.4g} channel",
                            capacity, engine.particles, engine.length, engine.width),
                limit);
}

toml::table parse_toml(const std::string& text, const std::string& where) {
  try {
    return toml::parse(text, where);
  } catch (const toml::parse_error& e) {
    throw SceneError(fmt::format("{}:{}:{}: TOML syntax error: {}", where, e.source().begin.line,
                                 e.source().begin.column, e.description()));
  }
}

// The entries of [sweep] in the order they are written: toml++ keeps tables sorted by key, but
// the documented order of a sweep's points follows the file.
std::vector<std::pair<std::string, const toml::node*>> sweep_entries(const toml::table& file) {
  std::vector<std::pair<std::string, const toml::node*>> entries;
  if (const toml::table* sweep = file.get_as<toml::table>(kSweepSection))
    for (auto&& [k, node] : *sweep) entries.emplace_back(std::string(k.str()), &node);
  const auto position = [](const toml::node* n) {
    return std::pair(n->source().begin.line, n->source().begin.column);
  };
  std::stable_sort(entries.begin(), entries.end(), [&](const auto& a, const auto& b) {
    return position(a.second) < position(b.second);
  });
  return entries;
}

// An override with the place it came from, for messages: {"collisions.e_n=0.9",
// "sweep.\"collisions.e_n\""}.
struct LabelledOverride {
  std::string argument;
  std::string label;
};

Scene build_scene(const toml::table& file, const std::string& text,
                  const std::filesystem::path& path, const std::vector<std::string>& overrides,
                  const std::vector<LabelledOverride>& labelled) {
  const std::string where = path.string();
  SceneReader reader(file, text, where);
  for (const auto& o : overrides) reader.add_override(o);
  for (const auto& o : labelled) reader.add_override(o.argument, o.label);
  reader.check_layout();

  Scene scene;
  scene.path = path;
  scene.text = text;
  scene.overrides = overrides;
  for (const auto& o : labelled) scene.overrides.push_back(o.argument);
  for (const auto& [key, node] : sweep_entries(file)) scene.swept_keys.push_back(key);

  const auto name = reader.string("", "name");
  if (!name) reader.missing("", "name");
  if (!is_valid_name(*name))
    reader.reject("", "name", "is not a valid name",
                  allowed_text(*find_key(*find_section(""), "name")));
  scene.name = *name;

  EngineConfig& e = scene.engine;
  e.particles = int(reader.integer("system", "particles").value_or(900));
  e.width = reader.real("system", "width").value_or(31.0);
  scene.area_fraction = reader.real("system", "area_fraction").value_or(0.56);
  const std::string boundary = reader.string("system", "boundary_y").value_or("walls");
  if (boundary == "walls")
    e.boundary_y = BoundaryY::walls;
  else if (boundary == "periodic")
    e.boundary_y = BoundaryY::periodic;
  else
    reader.reject("system", "boundary_y", "is not a boundary", "\"walls\" or \"periodic\"");
  e.gravity = reader.real("system", "gravity").value_or(1.0);
  e.seed = std::uint64_t(reader.integer("system", "seed").value_or(1));
  e.temperature = reader.real("system", "temperature").value_or(1.0);
  e.cell_size = reader.real("system", "cell_size").value_or(0.0);
  if (e.cell_size > 0 && e.cell_size < 1)
    reader.reject("system", "cell_size", "is out of range",
                  "cell_size = 0 (automatic) or cell_size >= 1");

  e.e_n = reader.real("collisions", "e_n").value_or(0.8);
  e.e_w = reader.real("collisions", "e_w").value_or(e.e_n);  // the wall as a disk of infinite mass
  e.beta_w = reader.real("collisions", "beta_w").value_or(0.9);
  e.tc = reader.real("collisions", "tc").value_or(1e-5);

  RunSettings& run = scene.run;
  if (const auto warmup = reader.real_or_auto("run", "warmup")) {
    run.warmup_auto = warmup->is_auto;
    if (!warmup->is_auto) run.warmup = warmup->value;
  }
  // Only used with warmup = "auto"; accepted (and range-checked) with a numeric warmup too.
  run.warmup_max = reader.real("run", "warmup_max").value_or(run.warmup_max);
  run.steady_window = reader.real("run", "steady_window").value_or(run.steady_window);
  run.sample = reader.real("run", "sample").value_or(3e5);
  run.sample_every = reader.real("run", "sample_every").value_or(0.0);

  StatsSettings& st = scene.stats;
  st.bins = int(reader.integer("stats", "bins").value_or(st.bins));
  st.mean = reader.string("stats", "mean").value_or(st.mean);
  if (st.mean != "bin_instantaneous" && st.mean != "bin_time_averaged" &&
      st.mean != "channel_instantaneous")
    reader.reject("stats", "mean", "is not a fluctuation mean", std::string(kMeanNames));
  st.u_hist_bins = int(reader.integer("stats", "u_hist_bins").value_or(st.u_hist_bins));
  st.u_hist_max = reader.real("stats", "u_hist_max").value_or(st.u_hist_max);
  st.cx_hist_bins = int(reader.integer("stats", "cx_hist_bins").value_or(st.cx_hist_bins));
  const auto cx_min = reader.real("stats", "cx_min");
  const auto cx_max = reader.real("stats", "cx_max");
  st.cx_min = cx_min.value_or(st.cx_min);
  st.cx_max = cx_max.value_or(st.cx_max);
  // Both given: an explicit range, unless both are 0 (automatic). With only one given, the
  // other keeps its default 0 and cx_max <= cx_min means automatic, as documented.
  if (cx_min && cx_max && st.cx_max <= st.cx_min && !(st.cx_min == 0 && st.cx_max == 0))
    reader.reject("stats", "cx_max",
                  fmt::format("is not above stats.cx_min = {}", format_number(st.cx_min)),
                  std::string(kCxRangeText));
  st.pair_range = reader.real("stats", "pair_range").value_or(st.pair_range);
  const auto pair_resolution = reader.real("stats", "pair_resolution");
  st.pair_resolution = pair_resolution.value_or(st.pair_resolution);
  if (!(st.pair_resolution < st.pair_range))
    reader.reject(
        "stats", "pair_resolution",
        fmt::format("{}is not below stats.pair_range = {}",
                    pair_resolution ? "" : fmt::format("(default {}) ", st.pair_resolution),
                    format_number(st.pair_range)),
        "0 < pair_resolution < pair_range");
  st.blocks = int(reader.integer("stats", "blocks").value_or(st.blocks));

  scene.output.trajectory_every =
      reader.real("output", "trajectory_every").value_or(scene.output.trajectory_every);
  scene.output.checkpoint_every =
      reader.real("output", "checkpoint_every").value_or(scene.output.checkpoint_every);

  RenderSettings& rs = scene.render;
  rs.every = reader.real("render", "every").value_or(rs.every);
  rs.frames = reader.boolean("render", "frames").value_or(rs.frames);
  rs.width = int(reader.integer("render", "width").value_or(rs.width));
  rs.height = int(reader.integer("render", "height").value_or(rs.height));
  rs.color_by = reader.string("render", "color_by").value_or(rs.color_by);
  if (rs.color_by != "ux" && rs.color_by != "uy" && rs.color_by != "speed" && rs.color_by != "cx" &&
      rs.color_by != "density")
    reader.reject("render", "color_by", "is not a field", std::string(kColorByNames));
  rs.colormap = reader.string("render", "colormap").value_or(rs.colormap);
  if (rs.colormap != "auto" && rs.colormap != "viridis" && rs.colormap != "coolwarm")
    reader.reject("render", "colormap", "is not a colour map", std::string(kColormapNames));
  if (const auto range = reader.range_or_auto("render", "range")) {
    rs.range_auto = range->is_auto;
    rs.range_lo = range->lo;
    rs.range_hi = range->hi;
  }
  rs.gl = reader.string("render", "gl").value_or(rs.gl);
  if (rs.gl != "auto" && rs.gl != "osmesa" && rs.gl != "egl")
    reader.reject("render", "gl", "is not a GL backend", std::string(kGlNames));

  rs.camera = reader.string("render", "camera").value_or(rs.camera);
  if (rs.camera != "channel" && rs.camera != "window" && rs.camera != "wall")
    reader.reject("render", "camera", "is not a camera", std::string(kCameraNames));
  if (const auto xr = reader.pair("render", "x_range")) {
    rs.x_range_set = true;
    rs.x_lo = xr->first;
    rs.x_hi = xr->second;
  }
  if (rs.camera != "channel" && !rs.x_range_set)
    reader.fail(
        fmt::format("render.x_range is missing; render.camera = \"{}\" needs it; allowed: {}",
                    rs.camera, kXRangeText));
  rs.wall = reader.string("render", "wall").value_or(rs.wall);
  if (rs.wall != "bottom" && rs.wall != "top")
    reader.reject("render", "wall", "is not a wall", std::string(kWallNames));
  const auto wall_depth = reader.real("render", "wall_depth");
  // The default is 6 d, or the whole width of a narrower channel.
  rs.wall_depth = wall_depth.value_or(std::min(rs.wall_depth, e.width));
  rs.comoving = reader.boolean("render", "comoving").value_or(rs.comoving);
  rs.comoving_lo = 1, rs.comoving_hi = st.bins;
  if (const auto b = reader.bin_pair("render", "comoving_bins", st.bins))
    rs.comoving_lo = b->first, rs.comoving_hi = b->second;
  rs.bin_lines = reader.boolean("render", "bin_lines").value_or(rs.bin_lines);
  rs.bin_numbers = reader.boolean("render", "bin_numbers").value_or(rs.bin_numbers);
  rs.spacetime = reader.boolean("render", "spacetime").value_or(rs.spacetime);
  rs.spacetime_lo = 1, rs.spacetime_hi = st.bins;
  if (const auto b = reader.bin_pair("render", "spacetime_bins", st.bins))
    rs.spacetime_lo = b->first, rs.spacetime_hi = b->second;
  rs.spacetime_columns =
      int(reader.integer("render", "spacetime_columns").value_or(rs.spacetime_columns));
  if (const auto range = reader.range_or_auto("render", "spacetime_range")) {
    rs.spacetime_range_auto = range->is_auto;
    if (!range->is_auto) rs.spacetime_range_lo = range->lo, rs.spacetime_range_hi = range->hi;
  }
  if (rs.spacetime_columns == 1)
    reader.reject("render", "spacetime_columns", "is out of range",
                  "0 (one column per d, at most 4096) or 2 <= spacetime_columns <= 10000");
  rs.window = int(reader.integer("render", "window").value_or(rs.window));
  if (auto p = reader.panels("render", "panels", st.bins)) rs.panels = std::move(*p);
  if (rs.spacetime && rs.every <= 0)
    reader.reject("render", "spacetime", "needs frames: its rows are taken at the frames",
                  "spacetime = false, or render.every > 0");
  if (!rs.panels.empty() && rs.every <= 0)
    reader.reject("render", "panels", "needs frames to be drawn into",
                  "no panels, or render.every > 0");

  MovieSettings& ms = scene.movie;
  ms.enabled = reader.boolean("movie", "enabled").value_or(ms.enabled);
  ms.fps = int(reader.integer("movie", "fps").value_or(ms.fps));
  ms.crf = int(reader.integer("movie", "crf").value_or(ms.crf));
  ms.preset = reader.string("movie", "preset").value_or(ms.preset);
  {
    // x264's own list (x264.h, x264_preset_names): checked here so a typo fails before the run.
    static constexpr std::string_view kPresets[] = {"ultrafast", "superfast", "veryfast",
                                                    "faster",    "fast",      "medium",
                                                    "slow",      "slower",    "veryslow"};
    if (std::find(std::begin(kPresets), std::end(kPresets), ms.preset) == std::end(kPresets))
      reader.reject("movie", "preset", "is not an x264 preset", std::string(kPresetNames));
  }
  if (ms.enabled && scene.render.every <= 0)
    reader.reject("movie", "enabled", "needs frames to make a movie from",
                  "enabled = false, or render.every > 0");
  if (!rs.frames && rs.every > 0 && !ms.enabled)
    reader.reject("render", "frames", "leaves the frames nowhere to go without a movie",
                  "frames = true, or movie.enabled = true");

  // Geometry: rules that involve more than one key.
  if (e.boundary_y == BoundaryY::periodic && e.particles < 2)
    reader.reject("system", "particles",
                  "never collides in a periodic box, so no collision target can be reached",
                  "particles >= 2 when system.boundary_y = \"periodic\"");
  if (e.boundary_y == BoundaryY::periodic && e.width < kMinPeriodicWidth)
    reader.reject("system", "width", "is too narrow for system.boundary_y = \"periodic\"",
                  fmt::format("width >= {} when periodic", format_number(kMinPeriodicWidth)));
  e.length = channel_length(e.particles, scene.area_fraction, e.width);
  if (e.length < kMinLength) {
    const double max_nu = std::numbers::pi * e.particles / (4 * kMinLength * e.width);
    reader.reject(
        "system", "area_fraction",
        fmt::format("gives a channel length L = pi N / (4 nu W) = {:.4g} < {} for particles = {} "
                    "and width = {}",
                    e.length, format_number(kMinLength), e.particles, format_number(e.width)),
        fmt::format("L >= {}, i.e. area_fraction <= {:.4g} (or more particles)",
                    format_number(kMinLength), std::floor(max_nu * 1e4) / 1e4));
  }
  // [render] rules that need the channel's geometry.
  if (rs.camera == "wall" && e.boundary_y != BoundaryY::walls)
    reader.reject("render", "camera", "shows a wall, but this channel has none",
                  "\"channel\" or \"window\" when system.boundary_y = \"periodic\"");
  if (rs.x_range_set && rs.x_hi - rs.x_lo > e.length * (1 + 1e-12))
    reader.reject("render", "x_range",
                  fmt::format("is longer than the channel (L = {:.4g})", e.length),
                  std::string(kXRangeText));
  if (rs.wall_depth > e.width)
    reader.reject("render", "wall_depth",
                  fmt::format("is deeper than the channel is wide (system.width = {})",
                              format_number(e.width)),
                  "0 < wall_depth <= system.width");
  check_packing(reader, e, scene.area_fraction);
  return scene;
}

// ---- sweeps ------------------------------------------------------------------------------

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
  for (const auto& s : known_sections())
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

}  // namespace

Scene parse_scene(const std::string& text, const std::filesystem::path& path,
                  const std::vector<std::string>& overrides) {
  const toml::table file = parse_toml(text, path.string());
  return build_scene(file, text, path, overrides, {});
}

Sweep parse_sweep(const std::string& text, const std::filesystem::path& path,
                  const std::vector<std::string>& overrides) {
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
    return sweep;
  }
  const auto fail = [&](const std::string& label, const std::string& what) {
    // "sweep."k" = [] is empty" reads as one phrase; other messages follow a colon.
    throw SceneError(
        fmt::format("{}: {}{}{}", where, label, what.starts_with("=") ? " " : ": ", what));
  };
  if (!section->is_table())
    throw SceneError(fmt::format("{}: sweep = {} is {}; allowed: {}", where,
                                 value_text(*section, text), type_name(*section), kSweepAllowed));

  struct Axis {
    std::string key, label, short_name;
    std::vector<SweepValue> values;
  };
  std::vector<Axis> axes;
  for (const auto& [key, node] : sweep_entries(file)) {
    const std::string label = fmt::format("sweep.\"{}\"", key);
    const auto dot = key.find('.');
    const std::string section_name = dot == std::string::npos ? "" : key.substr(0, dot);
    const std::string key_name = dot == std::string::npos ? key : key.substr(dot + 1);
    const SectionSpec* spec_section = find_section(section_name);
    if (!spec_section || section_name == kSweepSection)
      fail(label, unknown_section_message(section_name) +
                      "; a swept key is written \"section.key\", e.g. \"collisions.e_n\"");
    const KeySpec* spec = find_key(*spec_section, key_name);
    if (!spec) fail(label, unknown_key_message(*spec_section, key_name));
    if (spec_section->name.empty() && spec->key == "name")
      fail(label,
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
        fail(label, fmt::format("is swept, so --set {} would replace the whole list; allowed: "
                                "edit the list in the file, or --set keys that are not swept",
                                o));
    }
    const std::string allowed =
        fmt::format("a non-empty list of distinct values, each {}", allowed_text(*spec));
    const toml::array* list = node->as_array();
    if (!list)
      fail(label, fmt::format("= {} is {}, not a list; allowed: {}, e.g. \"{}\" = [{}]",
                              value_text(*node, text), type_name(*node), allowed, key,
                              value_text(*node, text)));
    if (list->empty()) fail(label, fmt::format("= [] is empty; allowed: {}", allowed));
    Axis axis{key, label, short_key(*spec_section, *spec), {}};
    for (const toml::node& element : *list) {
      if (element.is_table() || element.is_array())
        fail(label, fmt::format("holds {} ({}); allowed: {}", type_name(element),
                                value_text(element, text), allowed));
      SweepValue v = sweep_value(element, text);
      for (const SweepValue& seen : axis.values)
        if (same_value(seen, v))
          fail(label, fmt::format("lists the value {} twice (as {} and {}); allowed: {}", seen.toml,
                                  seen.toml, v.toml, allowed));
      axis.values.push_back(std::move(v));
    }
    axes.push_back(std::move(axis));
  }
  if (axes.empty())
    fail("[sweep]",
         fmt::format("is empty; allowed: {}, or no [sweep] for a single run", kSweepAllowed));

  // The cartesian product as nested loops: the first key is the outermost, the last varies
  // fastest, so the points of fig1 come out in the order the paper's axis runs.
  std::size_t count = 1;
  for (const Axis& a : axes) {
    count *= a.values.size();
    if (count > 100000)
      fail("[sweep]", "has more than 100000 points; allowed: at most 100000 points");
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
      fail("[sweep]", fmt::format("gives the folder name {}..., longer than 200 characters; "
                                  "allowed: shorter values",
                                  point.folder.substr(0, 60)));
    for (const SweepPoint& p : sweep.points)
      if (p.folder == point.folder)
        fail("[sweep]", fmt::format("gives two points the same folder {} (values that differ "
                                    "only in characters replaced by '_'); allowed: values whose "
                                    "letters, digits, '.', '_', '+', '-' differ",
                                    point.folder));
    sweep.points.push_back(std::move(point));
    for (std::size_t k = axes.size(); k-- > 0;) {
      if (++index[k] < axes[k].values.size()) break;
      index[k] = 0;
    }
  }
  sweep.name = sweep.points.front().scene.name;  // --set name= may have changed it
  return sweep;
}

namespace {

std::string read_scene_text(const std::filesystem::path& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(status))
    throw SceneError(fmt::format("{}: scene file not found", path.string()));
  if (std::filesystem::is_directory(status))
    throw SceneError(fmt::format("{}: is a directory, not a scene file", path.string()));
  // stdio rather than iostreams: a failed read (EIO, ...) must be an error, not an empty scene.
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (!file)
    throw SceneError(
        fmt::format("{}: cannot read the scene file: {}", path.string(), std::strerror(errno)));
  std::string text;
  char buffer[1 << 16];
  size_t got;
  while ((got = std::fread(buffer, 1, sizeof buffer, file)) > 0 && text.size() <= kMaxSceneBytes)
    text.append(buffer, got);
  const int err = errno;
  const bool failed = std::ferror(file);
  std::fclose(file);
  if (failed)
    throw SceneError(
        fmt::format("{}: cannot read the scene file: {}", path.string(), std::strerror(err)));
  // Also stops /dev/zero and the like, which would otherwise be read forever.
  if (text.size() > kMaxSceneBytes)
    throw SceneError(fmt::format("{}: larger than {} bytes; a scene is a short text file",
                                 path.string(), kMaxSceneBytes));
  return text;
}

}  // namespace

Scene load_scene(const std::filesystem::path& path, const std::vector<std::string>& overrides) {
  return parse_scene(read_scene_text(path), path, overrides);
}

Sweep load_sweep(const std::filesystem::path& path, const std::vector<std::string>& overrides) {
  return parse_sweep(read_scene_text(path), path, overrides);
}

}  // namespace gpf
