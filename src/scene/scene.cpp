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
#include "scene/schema.hpp"
#include "scene/toml_nesting.hpp"

namespace gpf {
namespace {

using schema::kInf;
// Smallest channel length and periodic width: below three diameters the minimum-image pair
// search of the engine is not meaningful.
constexpr double kMinLength = 3;
constexpr double kMinPeriodicWidth = 3;
// Longest channel: beyond it positions lose the resolution of a collision (and the lattice's
// column count its int).
constexpr double kMaxLength = 1e9;
constexpr size_t kMaxSceneBytes = 1 << 20;
// The table of a sweep's lists: not a section of scene keys, so not in known_sections().
constexpr std::string_view kSweepSection = "sweep";
constexpr std::string_view kSweepAllowed =
    "a section [sweep] of \"section.key\" = [value, ...], e.g. \"collisions.e_n\" = [0.9, 0.8]";

using schema::allowed_text;
using schema::Bounds;
using schema::find_key;
using schema::find_section;
using schema::format_number;
using schema::full_key;
using schema::KeySpec;
using schema::Kind;
using schema::SectionSpec;
using schema::Value;

const std::vector<SectionSpec>& known_sections() {
  return schema::sections();
}

constexpr std::string_view kXRangeText =
    "[x0, x1] in d with finite x0 < x1 and x1 - x0 <= the channel length, e.g. [0, 40]";
constexpr std::string_view kCxRangeText =
    "cx_min = cx_max = 0 (automatic range) or cx_min < cx_max";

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

// A folder name in every file system and shell: no option-like "-rf", no "..", not too long for
// renders/<name>/ and a sweep's points below it.
constexpr std::size_t kMaxNameLength = 128;

bool is_valid_name(std::string_view s) {
  if (s.empty() || s.size() > kMaxNameLength || !std::isalnum(static_cast<unsigned char>(s[0])))
    return false;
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
               bare && (key->field.kind == Kind::string || key->field.kind == Kind::choice)
                   ? as_string
                   : "v = " + text,
               {}};
    if (toml_nesting(o.doc).depth > kMaxTomlNesting)
      fail_here(fmt::format("'{}' is nested more than {} levels deep; allowed: {}",
                            text.size() > 40 ? text.substr(0, 37) + "..." : text, kMaxTomlNesting,
                            allowed_text(*key)));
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
    const Found f = lookup(section, key, Kind::bin_band);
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
  std::optional<std::vector<Panel>> panels(std::string_view section, std::string_view key,
                                           int bins) const {
    const Found f = lookup(section, key, Kind::panels);
    if (!f.node) return std::nullopt;
    const auto* list = f.node->as_array();
    if (!list) wrong_type(f);
    std::vector<Panel> out;
    for (std::size_t i = 0; i < list->size(); ++i) {
      const std::string name = fmt::format("{}[{}]", f.key(), i);
      const auto bad = [&](const std::string& what, std::string_view allowed) {
        fail(fmt::format("{}{} {}; allowed: {}", name, f.origin, what, allowed));
      };
      const toml::table* t = list->get(i)->as_table();
      if (!t)
        bad(fmt::format("is {}, not a table", type_name(*list->get(i))), allowed_text(*f.spec));
      for (auto&& [k, node] : *t)
        if (k.str() != "kind" && k.str() != "bins" && k.str() != "at")
          bad(fmt::format("has the unknown key {}", k.str()), "keys kind, bins, at");
      Panel p;
      const auto* kind = t->get_as<std::string>("kind");
      if (!kind) bad("has no kind (a string)", allowed_names<PanelKind>());
      const auto parsed = from_name<PanelKind>(kind->get());
      if (!parsed)
        bad(fmt::format("has kind = \"{}\", not a panel kind", kind->get()),
            allowed_names<PanelKind>());
      p.kind = *parsed;
      const bool pdf = p.kind == PanelKind::pdf_ux || p.kind == PanelKind::pdf_uy;
      const std::string bins_allowed =
          fmt::format("bins = [b, ...], 1 to 6 distinct integers 1 <= b <= stats.bins = {}", bins);
      if (const toml::node* b = t->get("bins")) {
        if (!pdf)
          bad(fmt::format("has bins, but a {} profile spans all bins", name_of(p.kind)),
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

  // One of the key's names, as a string.
  std::optional<std::string> choice(std::string_view section, std::string_view key) const {
    const Found f = lookup(section, key, Kind::choice);
    if (!f.node) return std::nullopt;
    const auto* v = f.node->as_string();
    if (!v) wrong_type(f);
    const auto& names = f.spec->field.names;
    if (std::find(names.begin(), names.end(), v->get()) == names.end())
      fail(fmt::format("{} = {} is not {}; allowed: {}", f.key(), f.shown(), f.spec->field.what,
                       allowed_text(*f.spec)));
    return v->get();
  }

  // A list of bands [lo, hi] of integers 1 <= lo <= hi <= bins.
  std::optional<std::vector<BinBand>> bin_bands(std::string_view section, std::string_view key,
                                                int bins) const {
    const Found f = lookup(section, key, Kind::bin_bands);
    if (!f.node) return std::nullopt;
    const auto bad = [&](const std::string& problem) {
      fail(fmt::format("{} = {} {}; allowed: {} (stats.bins = {})", f.key(), f.shown(), problem,
                       allowed_text(*f.spec), bins));
    };
    const auto* list = f.node->as_array();
    if (!list) wrong_type(f);
    if (list->size() > 16) bad(fmt::format("has {} bands", list->size()));
    std::vector<BinBand> out;
    for (const toml::node& element : *list) {
      const auto* pair = element.as_array();
      if (!pair || pair->size() != 2) bad("holds an element that is not [lo, hi]");
      std::int64_t v[2] = {0, 0};
      for (std::size_t i = 0; i < 2; ++i) {
        const auto* in = pair->get(i)->as_integer();
        if (!in) bad(fmt::format("holds {}, not an integer", type_name(*pair->get(i))));
        v[i] = in->get();
      }
      if (v[0] < 1 || v[1] > bins || v[0] > v[1]) bad("holds a range that is not a band of bins");
      out.push_back({int(v[0]), int(v[1])});
    }
    return out;
  }

  // The key's value if the scene (or an override) gives one, checked against its kind, bounds
  // and names; bins is stats.bins, for the keys that name bins.
  std::optional<Value> read(const KeySpec& k, int bins) const {
    const std::string_view s = k.section, n = k.key;
    const auto wrap = [](auto v) -> std::optional<Value> {
      if (!v) return std::nullopt;
      return Value(*v);
    };
    switch (k.field.kind) {
      case Kind::integer:
        return wrap(integer(s, n));
      case Kind::real:
        return wrap(real(s, n));
      case Kind::string:
        return wrap(string(s, n));
      case Kind::boolean:
        return wrap(boolean(s, n));
      case Kind::choice:
        return wrap(choice(s, n));
      case Kind::real_or_auto:
        if (const auto r = real_or_auto(s, n))
          return Value(schema::RealOrAuto{r->is_auto, r->value});
        return std::nullopt;
      case Kind::range_or_auto:
        if (const auto r = range_or_auto(s, n))
          return Value(schema::RangeOrAuto{r->is_auto, r->lo, r->hi});
        return std::nullopt;
      case Kind::pair:
        if (const auto p = pair(s, n))
          return Value(schema::OptionalPair{true, p->first, p->second});
        return std::nullopt;
      case Kind::bin_band:
        if (const auto b = bin_pair(s, n, bins)) return Value(BinBand{b->first, b->second});
        return std::nullopt;
      case Kind::bin_bands:
        return wrap(bin_bands(s, n, bins));
      case Kind::panels:
        return wrap(panels(s, n, bins));
    }
    return std::nullopt;
  }

  bool given(std::string_view section, std::string_view key) const {
    return lookup(section, key, spec_of(section, key)->field.kind).node != nullptr;
  }

  // For rules beyond a single range: the named key, its value and what would be allowed.
  [[noreturn]] void reject(std::string_view section, std::string_view key,
                           const std::string& problem, const std::string& allowed) const {
    const Found f = lookup(section, key, spec_of(section, key)->field.kind);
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
    if (spec->field.kind != kind) throw std::logic_error("scene key read as the wrong kind");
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
    const std::string allowed = f.spec->field.kind == Kind::real
                                    ? "a number, " + allowed_text(*f.spec)
                                    : allowed_text(*f.spec);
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

// Before toml++ parses: a text nested deeper than any scene can overflow its stack.
void check_nesting(std::string_view text, const std::string& where) {
  const TomlNesting n = toml_nesting(text);
  if (n.depth > kMaxTomlNesting)
    throw SceneError(fmt::format(
        "{}:{}: nested more than {} levels deep (table headers, dotted keys, arrays and inline "
        "tables together); a scene needs only a few",
        where, n.line, kMaxTomlNesting));
}

toml::table parse_toml(const std::string& text, const std::string& where) {
  check_nesting(text, where);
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

  // Every key the scene gives, in schema order ([stats] before the keys that name its bins).
  for (const SectionSpec& section : known_sections())
    for (const KeySpec& key : section.keys) {
      if (section.name.empty() && key.key == "name") continue;
      if (const auto value = reader.read(key, scene.stats.bins)) key.field.set(scene, *value);
    }

  // Defaults that follow from other keys.
  EngineConfig& e = scene.engine;
  if (!reader.given("collisions", "e_w")) e.e_w = e.e_n;  // the wall as a disk of infinite mass
  RenderSettings& rs = scene.render;
  if (!reader.given("render", "wall_depth"))
    rs.frame.camera.wall_depth = std::min(rs.frame.camera.wall_depth, e.width);
  const StatsConfig& st = scene.stats;
  if (!reader.given("render", "comoving_bins")) rs.comoving_bins = {1, st.bins};
  if (!reader.given("render", "spacetime_bins")) rs.spacetime_bins = {1, st.bins};

  // Rules beyond a single key's range.
  if (e.gravity > 0 && e.gravity < 1e-6)
    reader.reject("system", "gravity", "is out of range",
                  "gravity = 0 (none) or 1e-6 <= gravity <= 1e6");
  if (e.cell_size > 0 && e.cell_size < 1)
    reader.reject("system", "cell_size", "is out of range",
                  "cell_size = 0 (automatic) or cell_size >= 1");
  // Both given: an explicit range, unless both are 0 (automatic). With only one given, the
  // other keeps its default 0 and cx_max <= cx_min means automatic, as documented.
  if (reader.given("stats", "cx_min") && reader.given("stats", "cx_max") &&
      st.cx_max <= st.cx_min && !(st.cx_min == 0 && st.cx_max == 0))
    reader.reject("stats", "cx_max",
                  fmt::format("is not above stats.cx_min = {}", format_number(st.cx_min)),
                  std::string(kCxRangeText));
  if (!(st.pair_resolution < st.pair_range))
    reader.reject("stats", "pair_resolution",
                  fmt::format("{}is not below stats.pair_range = {}",
                              reader.given("stats", "pair_resolution")
                                  ? ""
                                  : fmt::format("(default {}) ", st.pair_resolution),
                              format_number(st.pair_range)),
                  "0 < pair_resolution < pair_range");

  if (rs.frame.camera.kind != CameraKind::channel && !rs.x_range_set)
    reader.fail(
        fmt::format("render.x_range is missing; render.camera = \"{}\" needs it; allowed: {}",
                    name_of(rs.frame.camera.kind), kXRangeText));
  if (rs.spacetime_columns == 1)
    reader.reject("render", "spacetime_columns", "is out of range",
                  "0 (one column per d, at most 4096) or 2 <= spacetime_columns <= 10000");
  if (rs.spacetime && rs.every <= 0)
    reader.reject("render", "spacetime", "needs frames: its rows are taken at the frames",
                  "spacetime = false, or render.every > 0");
  if (!rs.panels.empty() && rs.every <= 0)
    reader.reject("render", "panels", "needs frames to be drawn into",
                  "no panels, or render.every > 0");
  const MovieSettings& ms = scene.movie;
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
  if (!(e.length <= kMaxLength))
    reader.reject("system", "area_fraction",
                  fmt::format("gives a channel length L = pi N / (4 nu W) = {:.4g} d for "
                              "particles = {} and width = {}, longer than {:g} d",
                              e.length, e.particles, format_number(e.width), kMaxLength),
                  fmt::format("area_fraction >= {:.4g} for these particles and width",
                              std::numbers::pi * e.particles / (4 * kMaxLength * e.width)));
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
  if (rs.frame.camera.kind == CameraKind::wall && e.boundary_y != BoundaryY::walls)
    reader.reject("render", "camera", "shows a wall, but this channel has none",
                  "\"channel\" or \"window\" when system.boundary_y = \"periodic\"");
  if (rs.x_range_set && rs.frame.camera.x1 - rs.frame.camera.x0 > e.length * (1 + 1e-12))
    reader.reject("render", "x_range",
                  fmt::format("is longer than the channel (L = {:.4g})", e.length),
                  std::string(kXRangeText));
  if (rs.frame.camera.wall_depth > e.width)
    reader.reject("render", "wall_depth",
                  fmt::format("is deeper than the channel is wide (system.width = {})",
                              format_number(e.width)),
                  "0 < wall_depth <= system.width");
  if (scene.waves.enabled && e.length / scene.waves.column_width < 8)
    reader.reject("waves", "column_width",
                  fmt::format("gives fewer than 8 columns in the channel (L = {:.4g})", e.length),
                  fmt::format("column_width <= L / 8 = {:.4g}", e.length / 8));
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

namespace {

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

}  // namespace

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
    expand_replicas(sweep);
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
    if (spec_section->name == "run" && spec->key == "replicas")
      fail(label,
           "the number of replicas cannot be swept: every point has the same; allowed: "
           "run.replicas in [run] or with --set");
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
  if (sweep.points.front().scene.run.replicas > 1 &&
      std::find(sweep.keys.begin(), sweep.keys.end(), "system.seed") != sweep.keys.end())
    fail("sweep.\"system.seed\"",
         fmt::format("cannot be swept with run.replicas = {}: the replicas take the seeds "
                     "system.seed, system.seed + 1, ... themselves; allowed: sweep system.seed "
                     "with run.replicas = 1, or give the first seed as system.seed",
                     sweep.points.front().scene.run.replicas));
  if (sweep.points.size() * std::size_t(sweep.points.front().scene.run.replicas) > 100000)
    fail("[sweep]", fmt::format("has {} points with run.replicas = {}, more than 100000 runs; "
                                "allowed: at most 100000 points times replicas",
                                sweep.points.size(), sweep.points.front().scene.run.replicas));
  expand_replicas(sweep);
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
