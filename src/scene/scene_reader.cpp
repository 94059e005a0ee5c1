#include "scene/scene_reader.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "scene/toml_nesting.hpp"

namespace gpf::scene_detail {
namespace {

constexpr std::size_t kMaxSceneBytes = 1 << 20;

// Before toml++ parses: a text nested deeper than any scene can overflow its stack.
void check_nesting(std::string_view text, const std::string& where) {
  const TomlNesting n = toml_nesting(text);
  if (n.depth > kMaxTomlNesting)
    throw SceneError(fmt::format(
        "{}:{}: nested more than {} levels deep (table headers, dotted keys, arrays and inline "
        "tables together); a scene needs only a few",
        where, n.line, kMaxTomlNesting));
}

}  // namespace

std::optional<double> number_of(const toml::node& node) {
  if (const auto* i = node.as_integer()) return double(i->get());
  if (const auto* fp = node.as_floating_point()) return fp->get();
  return std::nullopt;
}

bool is_bare_word(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-' ||
           c == '+';
  });
}

void SceneReader::fail(const std::string& message) const {
  throw SceneError(fmt::format("{}: {}", where_, message));
}

void SceneReader::add_override(const std::string& argument, const std::string& label) {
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

void SceneReader::check_layout() const {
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

std::optional<std::int64_t> SceneReader::integer(std::string_view section,
                                                 std::string_view key) const {
  const Found f = lookup(section, key, Kind::integer);
  if (!f.node) return std::nullopt;
  const auto* v = f.node->as_integer();
  if (!v) wrong_type(f);
  const std::int64_t x = v->get();
  if (!f.spec->bounds.contains(double(x))) out_of_range(f);
  return x;
}

std::optional<double> SceneReader::real(std::string_view section, std::string_view key) const {
  const Found f = lookup(section, key, Kind::real);
  if (!f.node) return std::nullopt;
  const std::optional<double> number = number_of(*f.node);
  if (!number) wrong_type(f);
  const double x = *number;
  if (!std::isfinite(x) || !f.spec->bounds.contains(x)) out_of_range(f);
  return x;
}

std::optional<SceneReader::RealOrAuto> SceneReader::real_or_auto(std::string_view section,
                                                                 std::string_view key) const {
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

std::optional<SceneReader::RangeOrAuto> SceneReader::range_or_auto(std::string_view section,
                                                                   std::string_view key) const {
  const Found f = lookup(section, key, Kind::range_or_auto);
  if (!f.node) return std::nullopt;
  const auto bad = [&](const std::string& problem) {
    fail(
        fmt::format("{} = {} {}; allowed: {}", f.key(), f.shown(), problem, allowed_text(*f.spec)));
  };
  if (const auto* s = f.node->as_string()) {
    if (s->get() == "auto") return RangeOrAuto{true, 0, 0};
    bad("is neither [lo, hi] nor \"auto\"");
  }
  const auto [lo, hi] = increasing_pair(f, bad, "lo must be below hi");
  return RangeOrAuto{false, lo, hi};
}

std::optional<std::pair<double, double>> SceneReader::pair(std::string_view section,
                                                           std::string_view key) const {
  const Found f = lookup(section, key, Kind::pair);
  if (!f.node) return std::nullopt;
  const auto bad = [&](const std::string& problem) {
    fail(
        fmt::format("{} = {} {}; allowed: {}", f.key(), f.shown(), problem, allowed_text(*f.spec)));
  };
  return increasing_pair(f, bad, "x0 must be below x1");
}

std::optional<std::pair<int, int>> SceneReader::bin_pair(std::string_view section,
                                                         std::string_view key, int bins) const {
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

std::optional<std::vector<Panel>> SceneReader::panels(std::string_view section,
                                                      std::string_view key, int bins) const {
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
    if (!t) bad(fmt::format("is {}, not a table", type_name(*list->get(i))), allowed_text(*f.spec));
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

std::optional<bool> SceneReader::boolean(std::string_view section, std::string_view key) const {
  const Found f = lookup(section, key, Kind::boolean);
  if (!f.node) return std::nullopt;
  const auto* v = f.node->as_boolean();
  if (!v) wrong_type(f);
  return v->get();
}

std::optional<std::string> SceneReader::string(std::string_view section,
                                               std::string_view key) const {
  const Found f = lookup(section, key, Kind::string);
  if (!f.node) return std::nullopt;
  const auto* v = f.node->as_string();
  if (!v) wrong_type(f);
  return v->get();
}

std::optional<std::string> SceneReader::choice(std::string_view section,
                                               std::string_view key) const {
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

std::optional<std::vector<BinBand>> SceneReader::bin_bands(std::string_view section,
                                                           std::string_view key, int bins) const {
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

std::optional<Value> SceneReader::read(const KeySpec& k, int bins) const {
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
      if (const auto r = real_or_auto(s, n)) return Value(schema::RealOrAuto{r->is_auto, r->value});
      return std::nullopt;
    case Kind::range_or_auto:
      if (const auto r = range_or_auto(s, n))
        return Value(schema::RangeOrAuto{r->is_auto, r->lo, r->hi});
      return std::nullopt;
    case Kind::pair:
      if (const auto p = pair(s, n)) return Value(schema::OptionalPair{true, p->first, p->second});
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

bool SceneReader::given(std::string_view section, std::string_view key) const {
  return lookup(section, key, spec_of(section, key)->field.kind).node != nullptr;
}

void SceneReader::reject(std::string_view section, std::string_view key, const std::string& problem,
                         const std::string& allowed) const {
  const Found f = lookup(section, key, spec_of(section, key)->field.kind);
  const std::string shown = f.node ? " = " + f.shown() : "";
  fail(fmt::format("{}{} {}; allowed: {}", f.key(), shown, problem, allowed));
}

void SceneReader::missing(std::string_view section, std::string_view key) const {
  const KeySpec* spec = spec_of(section, key);
  fail(fmt::format("{} is missing; allowed: {}", full_key(section, key), allowed_text(*spec)));
}

std::string SceneReader::trim(std::string s) {
  const auto not_space = [](unsigned char c) { return !std::isspace(c); };
  s.erase(s.begin(), std::find_if(s.begin(), s.end(), not_space));
  s.erase(std::find_if(s.rbegin(), s.rend(), not_space).base(), s.end());
  return s;
}

const KeySpec* SceneReader::spec_of(std::string_view section, std::string_view key) {
  const SectionSpec* s = find_section(section);
  const KeySpec* k = s ? find_key(*s, key) : nullptr;
  // Reading a key missing from the table is a programming error: the table is the contract.
  if (!k) throw std::logic_error("scene key not in the table: " + full_key(section, key));
  return k;
}

SceneReader::Found SceneReader::lookup(std::string_view section, std::string_view key,
                                       Kind kind) const {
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

void SceneReader::wrong_type(const Found& f) const {
  const std::string allowed = f.spec->field.kind == Kind::real
                                  ? "a number, " + allowed_text(*f.spec)
                                  : allowed_text(*f.spec);
  fail(fmt::format("{} = {} has the wrong type ({}); allowed: {}", f.key(), f.shown(),
                   type_name(*f.node), allowed));
}

void SceneReader::out_of_range(const Found& f) const {
  fail(fmt::format("{} = {} is out of range; allowed: {}", f.key(), f.shown(),
                   allowed_text(*f.spec)));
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

std::string read_scene_text(const std::filesystem::path& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(status))
    throw SceneError(fmt::format("{}: scene file not found", path.string()));
  if (std::filesystem::is_directory(status))
    throw SceneError(fmt::format("{}: is a directory, not a scene file", path.string()));
  // A fifo would block on open until some writer came, possibly never; a socket cannot be read.
  if (std::filesystem::is_fifo(status) || std::filesystem::is_socket(status))
    throw SceneError(
        fmt::format("{}: is a {}, not a scene file; allowed: a regular file (TOML text)",
                    path.string(), std::filesystem::is_fifo(status) ? "fifo" : "socket"));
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

}  // namespace gpf::scene_detail
