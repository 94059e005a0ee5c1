#pragma once
// The scene schema: every key a scene may hold, declared once with its type, unit, default,
// allowed values, meaning and the field of Scene it fills. Reading (scene.cpp), error messages,
// the scene's JSON echo in run.h5 and summary.json, `gpf keys` and the key tables of
// docs/scenes.md all come from here. Adding a key: one entry in schema.cpp, plus the code that
// uses its value (and a rule in build_scene if it depends on other keys).
#include <cstdint>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "scene/scene.hpp"

namespace gpf::schema {

enum class Kind {
  integer,
  real,
  string,
  boolean,
  choice,         // one of a list of names (string)
  real_or_auto,   // a number within the bounds, or "auto"
  range_or_auto,  // [lo, hi] of finite numbers lo < hi, or "auto"
  pair,           // [lo, hi] of finite numbers lo < hi; absent = not set
  bin_band,       // [lo, hi], integers 1 <= lo <= hi <= stats.bins
  bin_bands,      // a list of such bands
  panels          // an array of tables ([[render.panels]])
};

struct RealOrAuto {
  bool is_auto = false;
  double value = 0;
};
struct RangeOrAuto {
  bool is_auto = false;
  double lo = 0, hi = 0;
};
struct OptionalPair {
  bool set = false;
  double lo = 0, hi = 0;
};

// A key's value between the reader and the scene. Integers as int64, choices by name.
using Value = std::variant<std::int64_t, double, bool, std::string, RealOrAuto, RangeOrAuto,
                           OptionalPair, BinBand, std::vector<BinBand>, std::vector<Panel>>;

inline constexpr double kInf = std::numeric_limits<double>::infinity();

struct Bounds {
  double lo = -kInf, hi = kInf;
  bool lo_open = false, hi_open = false;
  bool contains(double v) const {
    if (v != v) return false;
    const bool above = lo_open ? v > lo : v >= lo;
    const bool below = hi_open ? v < hi : v <= hi;
    return above && below;
  }
};

// Where a key's value lives in Scene.
struct Binding {
  Kind kind;
  void (*set)(Scene&, const Value&);
  Value (*get)(const Scene&);
  std::span<const std::string_view> names{};  // choice: the allowed names
  std::string_view what{};                    // choice: "a camera", for "is not a camera"
};

struct KeySpec {
  std::string_view section;  // "" for the top level
  std::string_view key;
  Binding field;
  std::string_view unit{};          // "" for dimensionless values and names
  Bounds bounds{};                  // numbers: the allowed interval
  std::string_view allowed{};       // replaces the text generated from the bounds or names
  std::string_view default_text{};  // a default that follows from other keys ("= e_n")
  std::string_view meaning{};
};

struct SectionSpec {
  std::string_view name;  // "" for the top level
  std::vector<KeySpec> keys;
};

const std::vector<SectionSpec>& sections();
const SectionSpec* find_section(std::string_view name);
const KeySpec* find_key(const SectionSpec& section, std::string_view key);
std::string full_key(std::string_view section, std::string_view key);

// The allowed values as messages and the docs state them: "0 < e_n <= 1", "\"walls\" or
// \"periodic\"".
std::string allowed_text(const KeySpec& spec);
// The default as the docs state it: from a default-constructed Scene, or default_text.
std::string default_text(const KeySpec& spec);
// "number", "integer", "[lo, hi] or \"auto\"", ...
std::string_view type_text(const KeySpec& spec);
// A number as a scene would write it: 300, 0.1, 1e-05.
std::string format_number(double v);

// The key tables of docs/scenes.md: one Markdown table per section, the rows in schema order.
std::string keys_markdown(std::string_view section);

// The scene with every default filled in, as the run used it (summary.json "scene", run.h5).
nlohmann::ordered_json scene_json(const Scene& scene);
// What identifies a scene's results: the scene with every default filled in, as summary.json
// stores it under "scene", minus what cannot change a result: the file it was read from, the
// overrides that produced it, [render], [movie], output.checkpoint_every and output.log_every.
// Two scenes with the same identity give the same run, whatever their files' comments or
// [sweep] lists say.
std::string scene_identity(const Scene& scene);
// The identity of the scene a finished run's summary.json was written for; nullopt if the file
// is missing or cannot be read as a summary.
std::optional<std::string> stored_scene_identity(const std::filesystem::path& summary_json);

}  // namespace gpf::schema
