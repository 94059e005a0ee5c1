#pragma once
// A Scene from a parsed scene file: every key read, the defaults that follow from other keys,
// and the rules that involve more than one key. Internal to gpf_scene (parse_scene, the sweeps).
#include <toml++/toml.h>

#include <filesystem>
#include <string>
#include <vector>

#include "scene/scene.hpp"

namespace gpf::scene_detail {

// An override with the place it came from, for messages: {"collisions.e_n=0.9",
// "sweep.\"collisions.e_n\""}.
struct LabelledOverride {
  std::string argument;
  std::string label;
};

Scene build_scene(const toml::table& file, const std::string& text,
                  const std::filesystem::path& path, const std::vector<std::string>& overrides,
                  const std::vector<LabelledOverride>& labelled);

}  // namespace gpf::scene_detail
