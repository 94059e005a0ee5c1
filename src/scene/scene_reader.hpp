#pragma once
// Reading a scene: the TOML text parsed (its nesting measured first), --set overrides, and every
// key's value checked against its kind, bounds and names (SceneReader). The rules between keys
// are scene_rules.cpp's. Internal to gpf_scene.
#include <fmt/format.h>
#include <toml++/toml.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "scene/scene.hpp"
#include "scene/scene_messages.hpp"
#include "scene/schema.hpp"

namespace gpf::scene_detail {

// A TOML integer or float as a double; nullopt for any other value.
std::optional<double> number_of(const toml::node& node);
// Letters, digits, '.', '_', '-', '+': what --set may give unquoted.
bool is_bare_word(std::string_view s);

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

class SceneReader {
 public:
  SceneReader(const toml::table& file, std::string_view text, std::string where)
      : file_(file), text_(text), where_(std::move(where)) {}

  [[noreturn]] void fail(const std::string& message) const;

  void add_override(const std::string& argument, const std::string& label = {});

  // Unknown sections and keys, and sections that are not tables.
  void check_layout() const;

  std::optional<std::int64_t> integer(std::string_view section, std::string_view key) const;

  std::optional<double> real(std::string_view section, std::string_view key) const;

  // A number within the bounds, or the string "auto".
  struct RealOrAuto {
    bool is_auto = false;
    double value = 0;
  };
  std::optional<RealOrAuto> real_or_auto(std::string_view section, std::string_view key) const;

  // [lo, hi] with lo < hi, or the string "auto".
  struct RangeOrAuto {
    bool is_auto = false;
    double lo = 0, hi = 0;
  };
  std::optional<RangeOrAuto> range_or_auto(std::string_view section, std::string_view key) const;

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
                                                std::string_view key) const;

  // [lo, hi] of integers 1 <= lo <= hi <= bins.
  std::optional<std::pair<int, int>> bin_pair(std::string_view section, std::string_view key,
                                              int bins) const;

  // The overlay panels: an array of tables, each checked key by key.
  std::optional<std::vector<Panel>> panels(std::string_view section, std::string_view key,
                                           int bins) const;

  std::optional<bool> boolean(std::string_view section, std::string_view key) const;

  std::optional<std::string> string(std::string_view section, std::string_view key) const;

  // One of the key's names, as a string.
  std::optional<std::string> choice(std::string_view section, std::string_view key) const;

  // A list of bands [lo, hi] of integers 1 <= lo <= hi <= bins.
  std::optional<std::vector<BinBand>> bin_bands(std::string_view section, std::string_view key,
                                                int bins) const;

  // The key's value if the scene (or an override) gives one, checked against its kind, bounds
  // and names; bins is stats.bins, for the keys that name bins.
  std::optional<Value> read(const KeySpec& k, int bins) const;

  bool given(std::string_view section, std::string_view key) const;

  // For rules beyond a single range: the named key, its value and what would be allowed.
  [[noreturn]] void reject(std::string_view section, std::string_view key,
                           const std::string& problem, const std::string& allowed) const;

  [[noreturn]] void missing(std::string_view section, std::string_view key) const;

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

  static std::string trim(std::string s);

  static const KeySpec* spec_of(std::string_view section, std::string_view key);

  Found lookup(std::string_view section, std::string_view key, Kind kind) const;

  [[noreturn]] void wrong_type(const Found& f) const;

  [[noreturn]] void out_of_range(const Found& f) const;

  const toml::table& file_;
  std::string_view text_;
  std::string where_;
  std::vector<Override> overrides_;
};

// The scene's TOML, or a SceneError naming the place of a syntax error.
toml::table parse_toml(const std::string& text, const std::string& where);
// The entries of [sweep] in the order they are written: toml++ keeps tables sorted by key, but
// the documented order of a sweep's points follows the file.
std::vector<std::pair<std::string, const toml::node*>> sweep_entries(const toml::table& file);
// A scene file's text, or a SceneError: missing, a directory, unreadable, or too long.
std::string read_scene_text(const std::filesystem::path& path);

}  // namespace gpf::scene_detail
