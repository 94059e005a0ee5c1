#pragma once
// What the scene reader says about keys and values: the near miss of a misspelt key or section,
// the keys allowed where, and a value quoted as it was written. Internal to gpf_scene.
#include <toml++/toml.h>

#include <string>
#include <string_view>

#include "scene/schema.hpp"

namespace gpf::scene_detail {

using schema::allowed_text;
using schema::find_key;
using schema::find_section;
using schema::format_number;
using schema::full_key;
using schema::KeySpec;
using schema::Kind;
using schema::SectionSpec;
using schema::Value;

// The table of a sweep's lists: not a section of scene keys, so not in schema::sections().
inline constexpr std::string_view kSweepSection = "sweep";
inline constexpr std::string_view kSweepAllowed =
    "a section [sweep] of \"section.key\" = [value, ...], e.g. \"collisions.e_n\" = [0.9, 0.8]";

// "allowed keys in [stats]: bins, mean, ..." (the top level: its keys and the sections).
std::string allowed_keys_text(const SectionSpec& section);
// "unknown key stats.binz (did you mean stats.bins?); allowed keys in [stats]: ..."
std::string unknown_key_message(const SectionSpec& section, std::string_view key);
// "unknown section [statz] (did you mean [stats]?); allowed sections: ..."
std::string unknown_section_message(std::string_view name);

// "a string", "an integer", ...
std::string type_name(const toml::node& node);
// The characters of a one-line value in the document it was parsed from ("" if not available):
// users recognise what they typed, where a re-printed 0.95 would read 0.94999999999999996.
std::string source_text(const toml::node& node, std::string_view doc);
// The value as written, on one line and short enough for a message.
std::string value_text(const toml::node& node, std::string_view doc);

}  // namespace gpf::scene_detail
