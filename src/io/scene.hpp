#pragma once
// A scene: one TOML file that says what to simulate and how long. Every key is checked: an
// unknown key, a wrong type or a value out of range is a SceneError naming file, key and the
// allowed values.
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/config.hpp"

namespace gpf {

class SceneError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RunSettings {
  double warmup = 1e5;      // collisions per particle before sampling
  double sample = 3e5;      // collisions per particle while sampling
  double sample_every = 0;  // time between samples; 0 = derived from the collision time
};

struct Scene {
  std::string name;           // output goes to renders/<name>/ unless --out is given
  std::filesystem::path path; // the file it came from
  std::string text;           // the file's text, as read
  std::vector<std::string> overrides;  // --set arguments applied on top, in order
  double area_fraction = 0;   // mean nu; engine.length follows from it
  EngineConfig engine;
  RunSettings run;
};

// Reads and validates a scene; each override is "section.key=value" with a TOML value.
Scene load_scene(const std::filesystem::path& path, const std::vector<std::string>& overrides = {});

// Same from text already in memory (path is used in messages only).
Scene parse_scene(const std::string& text, const std::filesystem::path& path,
                  const std::vector<std::string>& overrides = {});

}  // namespace gpf
