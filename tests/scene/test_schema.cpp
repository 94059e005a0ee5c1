// The scene schema: each key's declaration drives reading, the JSON echo and the docs' tables.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "scene/scene.hpp"
#include "scene/schema.hpp"

namespace gpf {
namespace {

std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string marker(std::string_view section) {
  return section.empty() ? "<!-- generated from src/scene/schema.cpp: keys of the top level -->"
                         : "<!-- generated from src/scene/schema.cpp: keys of [" +
                               std::string(section) + "] -->";
}
constexpr std::string_view kEnd = "<!-- end of generated keys -->";

// docs/scenes.md holds, for every section, the table keys_markdown makes from the schema. After
// a change of the schema: GPF_UPDATE_DOCS=1 build/test_scene --gtest_filter='*Docs*'.
TEST(Schema, DocsKeyTablesAreTheSchemas) {
  const auto path = std::filesystem::path(GPF_SOURCE_DIR) / "docs" / "scenes.md";
  std::string doc = read_file(path);
  const bool update = std::getenv("GPF_UPDATE_DOCS") != nullptr;
  for (const schema::SectionSpec& s : schema::sections()) {
    const std::string begin = marker(s.name);
    const auto b = doc.find(begin);
    ASSERT_NE(b, std::string::npos) << "docs/scenes.md has no table of [" << s.name << "]";
    const auto from = b + begin.size() + 1;
    const auto e = doc.find(kEnd, from);
    ASSERT_NE(e, std::string::npos);
    const std::string want = schema::keys_markdown(s.name);
    if (update)
      doc.replace(from, e - from, want);
    else
      EXPECT_EQ(doc.substr(from, e - from), want)
          << "the table of [" << s.name << "] in docs/scenes.md differs from the schema";
  }
  if (update) std::ofstream(path) << doc;
}

TEST(Schema, EveryKeyHasAMeaningAndAnAllowedText) {
  for (const schema::SectionSpec& s : schema::sections())
    for (const schema::KeySpec& k : s.keys) {
      SCOPED_TRACE(schema::full_key(s.name, k.key));
      EXPECT_EQ(k.section, s.name);
      EXPECT_FALSE(k.meaning.empty());
      EXPECT_FALSE(schema::allowed_text(k).empty());
      EXPECT_FALSE(schema::default_text(k).empty());
    }
}

// Writing the echo of a scene back as TOML and reading it again gives the same scene: each key's
// reader and its binding agree on where the value lives.
TEST(Schema, TheJsonEchoReadsBackAsTheSameScene) {
  const Scene s = parse_scene(R"(name = "echo"
[system]
particles = 500
area_fraction = 0.3
[collisions]
e_n = 0.7
e_w = 0.95
[run]
warmup = "auto"
[stats]
bins = 12
mean = "bin_time_averaged"
[render]
every = 0.5
camera = "wall"
x_range = [3, 20]
wall = "top"
comoving_bins = [4, 6]
comoving_velocity = 2.5
range = [-1, 2]
panels = [{kind = "pdf_uy", bins = [1, 6]}, {kind = "nu", at = [0.1, 0.1, 0.3, 0.3]},
          {kind = "nu_x"}]
[waves]
enabled = true
bands = [[1, 2], [5, 8]]
every = 0.02
frame = "lab"
)",
                              "echo.toml");
  const nlohmann::ordered_json echo = schema::scene_json(s);
  std::string toml = "name = " + echo["name"].dump() + "\n";
  for (const auto& [section, keys] : echo.items()) {
    if (!keys.is_object()) continue;
    toml += "[" + section + "]\n";
    for (const auto& [key, value] : keys.items()) {
      if (value.is_null()) continue;
      if (key == "panels") {  // an array of inline tables
        toml += "panels = [";
        for (std::size_t i = 0; i < value.size(); ++i) {
          toml += i ? ", {" : "{";
          bool first = true;
          for (const auto& [pk, pv] : value[i].items())
            toml += std::string(first ? "" : ", ") + pk + " = " + pv.dump(), first = false;
          toml += "}";
        }
        toml += "]\n";
        continue;
      }
      toml += key + " = " + value.dump() + "\n";
    }
  }
  const Scene again = parse_scene(toml, "echo-again.toml");
  nlohmann::ordered_json a = schema::scene_json(again), b = echo;
  a.erase("file"), b.erase("file");
  EXPECT_EQ(a.dump(1), b.dump(1));
  EXPECT_EQ(schema::scene_identity(again), schema::scene_identity(s));
}

}  // namespace
}  // namespace gpf
