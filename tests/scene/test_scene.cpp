// Scene files: defaults, every kind of bad scene, and --set overrides. Each error test checks
// that the one message names the file, the key and what is allowed.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numbers>
#include <regex>
#include <string>
#include <vector>

#include "io/atomic_file.hpp"
#include "scene/scene.hpp"

namespace gpf {
namespace {

const std::filesystem::path kFile = "scenes/test.toml";

Scene parse(const std::string& text, const std::vector<std::string>& overrides = {}) {
  return parse_scene(text, kFile, overrides);
}

// The message of the SceneError that parsing must throw; fails the test if nothing is thrown.
std::string error_of(const std::string& text, const std::vector<std::string>& overrides = {}) {
  try {
    parse(text, overrides);
  } catch (const SceneError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no SceneError for:\n" << text;
  return "";
}

void expect_contains(const std::string& message, const std::vector<std::string>& parts) {
  for (const auto& p : parts)
    EXPECT_NE(message.find(p), std::string::npos) << "missing \"" << p << "\" in: " << message;
}

void expect_lacks(const std::string& message, const std::string& part) {
  EXPECT_EQ(message.find(part), std::string::npos)
      << "unexpected \"" << part << "\" in: " << message;
}

double expected_length(int n, double nu, double w) {
  return std::numbers::pi * n / (4 * nu * w);
}

// ---- good scenes -------------------------------------------------------------------------------

TEST(SceneParse, OnlyNameGivesAllDefaults) {
  const Scene s = parse("name = \"x\"\n");
  EXPECT_EQ(s.name, "x");
  EXPECT_EQ(s.path, kFile);
  EXPECT_EQ(s.text, "name = \"x\"\n");
  EXPECT_EQ(s.engine.particles, 900);
  EXPECT_DOUBLE_EQ(s.engine.width, 31.0);
  EXPECT_DOUBLE_EQ(s.area_fraction, 0.56);
  EXPECT_EQ(s.engine.boundary_y, BoundaryY::walls);
  EXPECT_DOUBLE_EQ(s.engine.gravity, 1.0);
  EXPECT_EQ(s.engine.seed, 1u);
  EXPECT_DOUBLE_EQ(s.engine.temperature, 1.0);
  EXPECT_DOUBLE_EQ(s.engine.cell_size, 0.0);
  EXPECT_DOUBLE_EQ(s.engine.e_n, 0.8);
  EXPECT_DOUBLE_EQ(s.engine.e_w, 0.8);
  EXPECT_DOUBLE_EQ(s.engine.beta_w, 0.9);
  EXPECT_DOUBLE_EQ(s.engine.tc, 1e-5);
  EXPECT_DOUBLE_EQ(s.run.warmup, 1e5);
  EXPECT_DOUBLE_EQ(s.run.sample, 3e5);
  EXPECT_DOUBLE_EQ(s.run.sample_every, 0.0);
  EXPECT_FALSE(s.run.warmup_auto);
  EXPECT_DOUBLE_EQ(s.run.warmup_max, 1e6);
  EXPECT_DOUBLE_EQ(s.run.steady_window, 2e4);
  EXPECT_EQ(s.stats.bins, 18);
  EXPECT_EQ(name_of(s.stats.mean), "bin_instantaneous");
  EXPECT_EQ(s.stats.u_hist_bins, 300);
  EXPECT_DOUBLE_EQ(s.stats.u_hist_max, 15.0);
  EXPECT_EQ(s.stats.tail_bootstrap, 200);
  EXPECT_EQ(s.stats.cx_hist_bins, 100);
  EXPECT_DOUBLE_EQ(s.stats.cx_min, 0.0);
  EXPECT_DOUBLE_EQ(s.stats.cx_max, 0.0);
  EXPECT_DOUBLE_EQ(s.stats.pair_range, 20.0);
  EXPECT_DOUBLE_EQ(s.stats.pair_resolution, 0.1);
  EXPECT_EQ(s.stats.blocks, 20);
  EXPECT_DOUBLE_EQ(s.output.trajectory_every, 0.0);
  EXPECT_DOUBLE_EQ(s.output.checkpoint_every, 300.0);
  // The paper's dense case: L = 40.7 d (docs/model.md#channel-geometry).
  EXPECT_NEAR(s.engine.length, 40.7, 0.05);
  EXPECT_DOUBLE_EQ(s.engine.length, expected_length(900, 0.56, 31));
}

TEST(SceneParse, EveryKeyIsRead) {
  const Scene s = parse(R"(
name = "all.keys_1"
[system]
particles = 400
width = 21.5
area_fraction = 0.3
boundary_y = "periodic"
gravity = 0
seed = 42
temperature = 2.5
cell_size = 1.5
[collisions]
e_n = 0.95
e_w = 0.7
beta_w = 0.25
tc = 0
[run]
warmup = 10
warmup_max = 5e5
steady_window = 1e3
sample = 2.5e3
sample_every = 0.125
[stats]
bins = 36
mean = "bin_time_averaged"
u_hist_bins = 41
u_hist_max = 6.5
cx_hist_bins = 200
cx_min = -2.5
cx_max = 12
pair_range = 10
pair_resolution = 0.25
blocks = 50
[output]
trajectory_every = 0.5
checkpoint_every = 60
)");
  EXPECT_EQ(s.name, "all.keys_1");
  EXPECT_EQ(s.engine.particles, 400);
  EXPECT_DOUBLE_EQ(s.engine.width, 21.5);
  EXPECT_DOUBLE_EQ(s.area_fraction, 0.3);
  EXPECT_EQ(s.engine.boundary_y, BoundaryY::periodic);
  EXPECT_DOUBLE_EQ(s.engine.gravity, 0.0);
  EXPECT_EQ(s.engine.seed, 42u);
  EXPECT_DOUBLE_EQ(s.engine.temperature, 2.5);
  EXPECT_DOUBLE_EQ(s.engine.cell_size, 1.5);
  EXPECT_DOUBLE_EQ(s.engine.e_n, 0.95);
  EXPECT_DOUBLE_EQ(s.engine.e_w, 0.7);
  EXPECT_DOUBLE_EQ(s.engine.beta_w, 0.25);
  EXPECT_DOUBLE_EQ(s.engine.tc, 0.0);
  EXPECT_DOUBLE_EQ(s.run.warmup, 10.0);
  EXPECT_DOUBLE_EQ(s.run.sample, 2500.0);
  EXPECT_DOUBLE_EQ(s.run.sample_every, 0.125);
  // A numeric warmup with warmup_max and steady_window given: accepted, the number is used.
  EXPECT_FALSE(s.run.warmup_auto);
  EXPECT_DOUBLE_EQ(s.run.warmup_max, 5e5);
  EXPECT_DOUBLE_EQ(s.run.steady_window, 1e3);
  EXPECT_EQ(s.stats.bins, 36);
  EXPECT_EQ(name_of(s.stats.mean), "bin_time_averaged");
  EXPECT_EQ(s.stats.u_hist_bins, 41);
  EXPECT_DOUBLE_EQ(s.stats.u_hist_max, 6.5);
  EXPECT_EQ(s.stats.cx_hist_bins, 200);
  EXPECT_DOUBLE_EQ(s.stats.cx_min, -2.5);
  EXPECT_DOUBLE_EQ(s.stats.cx_max, 12.0);
  EXPECT_DOUBLE_EQ(s.stats.pair_range, 10.0);
  EXPECT_DOUBLE_EQ(s.stats.pair_resolution, 0.25);
  EXPECT_EQ(s.stats.blocks, 50);
  EXPECT_DOUBLE_EQ(s.output.trajectory_every, 0.5);
  EXPECT_DOUBLE_EQ(s.output.checkpoint_every, 60.0);
  EXPECT_DOUBLE_EQ(s.engine.length, expected_length(400, 0.3, 21.5));
}

TEST(SceneParse, WallRestitutionDefaultsToDiskRestitution) {
  EXPECT_DOUBLE_EQ(parse("name = \"x\"\n[collisions]\ne_n = 0.93\n").engine.e_w, 0.93);
  const Scene both = parse("name = \"x\"\n[collisions]\ne_n = 0.93\ne_w = 0.5\n");
  EXPECT_DOUBLE_EQ(both.engine.e_n, 0.93);
  EXPECT_DOUBLE_EQ(both.engine.e_w, 0.5);
}

TEST(SceneParse, LengthFollowsFromAreaFraction) {
  // The paper's dilute case: nu = 0.015 gives L = 1520 d (docs/model.md#channel-geometry).
  const Scene dilute = parse("name = \"x\"\n[system]\narea_fraction = 0.015\n");
  EXPECT_NEAR(dilute.engine.length, 1520, 1);
  const Scene s =
      parse("name = \"x\"\n[system]\nparticles = 1000\nwidth = 20\narea_fraction = 0.5\n");
  EXPECT_DOUBLE_EQ(s.engine.length, std::numbers::pi * 1000 / (4 * 0.5 * 20));
  // Consistency: the box really has the requested area fraction.
  EXPECT_NEAR(1000 * std::numbers::pi / 4 / (s.engine.length * s.engine.width), 0.5, 1e-12);
}

TEST(SceneParse, RunLengthsAcceptFloatsAndIntegers) {
  const Scene s = parse("name = \"x\"\n[run]\nwarmup = 1e5\nsample = 300000\n");
  EXPECT_DOUBLE_EQ(s.run.warmup, 1e5);
  EXPECT_DOUBLE_EQ(s.run.sample, 3e5);
  // Real-valued keys take integers too.
  EXPECT_DOUBLE_EQ(parse("name = \"x\"\n[system]\nwidth = 25\n").engine.width, 25.0);
}

TEST(SceneParse, ScenesInTheRepositoryAreValid) {
  for (const char* name : {"quickstart", "plug-formation", "dilute-rough", "elastic-box"}) {
    const auto path =
        std::filesystem::path(GPF_SOURCE_DIR) / "scenes" / (std::string(name) + ".toml");
    SCOPED_TRACE(path.string());
    const Scene s = load_scene(path);
    EXPECT_EQ(s.name, name);
  }
  const Scene box = load_scene(std::filesystem::path(GPF_SOURCE_DIR) / "scenes/elastic-box.toml");
  EXPECT_EQ(box.engine.boundary_y, BoundaryY::periodic);
  EXPECT_DOUBLE_EQ(box.engine.gravity, 0.0);
  EXPECT_DOUBLE_EQ(box.engine.e_n, 1.0);
  EXPECT_EQ(box.engine.particles, 10000);
}

// ---- out of range --------------------------------------------------------------------------

TEST(SceneRange, MessageMatchesTheDocumentedForm) {
  EXPECT_EQ(error_of("name = \"x\"\n[collisions]\ne_n = 1.5\n"),
            "scenes/test.toml: collisions.e_n = 1.5 is out of range; allowed: 0 < e_n <= 1");
}

struct RangeCase {
  std::string section, line, key, allowed;
};

// Readable test names and failure output instead of a byte dump of the struct.
void PrintTo(const RangeCase& c, std::ostream* os) {
  *os << c.section << ": " << c.line;
}

std::string case_name(const ::testing::TestParamInfo<RangeCase>& info) {
  std::string name = info.param.key + "_" + std::to_string(info.index);
  std::replace_if(
      name.begin(), name.end(), [](char c) { return !std::isalnum(c); }, '_');
  return name;
}

class SceneRangeTest : public ::testing::TestWithParam<RangeCase> {};

TEST_P(SceneRangeTest, NamesFileKeyValueAndAllowedRange) {
  const RangeCase& c = GetParam();
  const std::string text = "name = \"x\"\n[" + c.section + "]\n" + c.line + "\n";
  const std::string value = c.line.substr(c.line.find('=') + 2);
  expect_contains(error_of(text), {"scenes/test.toml: ", c.section + "." + c.key + " = " + value,
                                   "out of range", "allowed: " + c.allowed});
}

INSTANTIATE_TEST_SUITE_P(
    AllBounds, SceneRangeTest,
    ::testing::Values(
        RangeCase{"system", "particles = 0", "particles",
                  "an integer, 1 <= particles <= 2147483647"},
        RangeCase{"system", "particles = 3000000000", "particles", "an integer, 1 <= particles <="},
        RangeCase{"system", "width = 1", "width", "1 < width <= 1000000"},
        RangeCase{"system", "width = -4.0", "width", "1 < width <= 1000000"},
        RangeCase{"system", "width = 1e300", "width", "1 < width <= 1000000"},
        RangeCase{"system", "area_fraction = 0", "area_fraction",
                  "1e-06 <= area_fraction < 0.9069"},
        RangeCase{"system", "area_fraction = 5e-324", "area_fraction",
                  "1e-06 <= area_fraction < 0.9069"},
        RangeCase{"system", "area_fraction = 0.95", "area_fraction",
                  "1e-06 <= area_fraction < 0.9069"},
        RangeCase{"system", "gravity = -1.0", "gravity", "gravity = 0 (none) or 1e-6 <= gravity"},
        RangeCase{"system", "gravity = inf", "gravity", "gravity = 0 (none) or 1e-6 <= gravity"},
        RangeCase{"system", "gravity = 1e12", "gravity", "gravity = 0 (none) or 1e-6 <= gravity"},
        RangeCase{"system", "gravity = 1e-308", "gravity",
                  "gravity = 0 (none) or 1e-6 <= gravity <= 1e6"},
        RangeCase{"system", "seed = -1", "seed", "an integer, seed >= 0"},
        RangeCase{"system", "temperature = 0", "temperature", "1e-12 <= temperature <= 1e12"},
        RangeCase{"system", "temperature = 1e300", "temperature", "1e-12 <= temperature"},
        RangeCase{"system", "cell_size = -1", "cell_size",
                  "cell_size = 0 (automatic) or cell_size >= 1"},
        RangeCase{"system", "cell_size = 0.5", "cell_size", "cell_size = 0 (automatic)"},
        RangeCase{"collisions", "e_n = 0", "e_n", "0 < e_n <= 1"},
        RangeCase{"collisions", "e_n = nan", "e_n", "0 < e_n <= 1"},
        RangeCase{"collisions", "e_w = 1.01", "e_w", "0 < e_w <= 1"},
        RangeCase{"collisions", "beta_w = -0.1", "beta_w", "0 <= beta_w <= 1"},
        RangeCase{"collisions", "beta_w = 1.1", "beta_w", "0 <= beta_w <= 1"},
        RangeCase{"collisions", "tc = -1e-5", "tc", "tc >= 0"},
        RangeCase{"run", "warmup = -1", "warmup", "a number >= 0 or \"auto\""},
        RangeCase{"run", "warmup = nan", "warmup", "a number >= 0 or \"auto\""},
        RangeCase{"run", "warmup_max = 0", "warmup_max", "warmup_max > 0"},
        RangeCase{"run", "steady_window = -2e4", "steady_window", "steady_window > 0"},
        RangeCase{"stats", "bins = 0", "bins", "an integer, 1 <= bins <= 1000"},
        RangeCase{"stats", "bins = 1001", "bins", "an integer, 1 <= bins <= 1000"},
        RangeCase{"stats", "u_hist_bins = 2", "u_hist_bins",
                  "an integer, 3 <= u_hist_bins <= 10001"},
        RangeCase{"stats", "u_hist_bins = 10002", "u_hist_bins",
                  "an integer, 3 <= u_hist_bins <= 10001"},
        RangeCase{"stats", "u_hist_max = 0", "u_hist_max", "u_hist_max > 0"},
        RangeCase{"stats", "cx_hist_bins = 2", "cx_hist_bins",
                  "an integer, 3 <= cx_hist_bins <= 100001"},
        RangeCase{"stats", "cx_hist_bins = 100002", "cx_hist_bins",
                  "an integer, 3 <= cx_hist_bins <= 100001"},
        RangeCase{"stats", "cx_min = -inf", "cx_min", "cx_min = cx_max = 0 (automatic range)"},
        RangeCase{"stats", "cx_max = nan", "cx_max", "cx_min = cx_max = 0 (automatic range)"},
        RangeCase{"stats", "pair_range = 0", "pair_range", "pair_range > 0"},
        RangeCase{"stats", "pair_resolution = 0", "pair_resolution",
                  "0 < pair_resolution < pair_range"},
        RangeCase{"stats", "blocks = 1", "blocks", "an integer, 2 <= blocks <= 10000"},
        RangeCase{"stats", "blocks = 10001", "blocks", "an integer, 2 <= blocks <= 10000"},
        RangeCase{"stats", "pair_every = -1", "pair_every", "pair_every = 0 (automatic) or >= 1"},
        RangeCase{"output", "trajectory_every = -1", "trajectory_every",
                  "trajectory_every >= 0 (0 = no trajectory)"},
        RangeCase{"output", "checkpoint_every = -0.5", "checkpoint_every",
                  "checkpoint_every >= 0 (0 = no checkpoints)"},
        RangeCase{"run", "sample = 0", "sample", "sample > 0"},
        RangeCase{"run", "sample_every = -0.5", "sample_every", "sample_every = 0"}),
    case_name);

TEST(SceneRange, BoundaryMustBeWallsOrPeriodic) {
  expect_contains(
      error_of("name = \"x\"\n[system]\nboundary_y = \"wall\"\n"),
      {"scenes/test.toml: ", "system.boundary_y = \"wall\"", "\"walls\" or \"periodic\""});
}

// ---- [run] warm-up: a number or "auto" ------------------------------------------------------

TEST(SceneWarmup, AutoFromTheFile) {
  const Scene s = parse("name = \"x\"\n[run]\nwarmup = \"auto\"\n");
  EXPECT_TRUE(s.run.warmup_auto);
  EXPECT_DOUBLE_EQ(s.run.warmup_max, 1e6);
  EXPECT_DOUBLE_EQ(s.run.steady_window, 2e4);
  const Scene t =
      parse("name = \"x\"\n[run]\nwarmup = \"auto\"\nwarmup_max = 2e5\nsteady_window = 5e3\n");
  EXPECT_TRUE(t.run.warmup_auto);
  EXPECT_DOUBLE_EQ(t.run.warmup_max, 2e5);
  EXPECT_DOUBLE_EQ(t.run.steady_window, 5e3);
}

TEST(SceneWarmup, NumbersStayNumbers) {
  for (const char* v : {"0", "1e5", "250000", "12.5"}) {
    SCOPED_TRACE(v);
    const Scene s = parse(std::string("name = \"x\"\n[run]\nwarmup = ") + v + "\n");
    EXPECT_FALSE(s.run.warmup_auto);
    EXPECT_DOUBLE_EQ(s.run.warmup, std::stod(v));
  }
}

TEST(SceneWarmup, AutoFromSet) {
  // A bare word, as typed on a command line; also as a quoted TOML string.
  for (const char* arg : {"run.warmup=auto", "run.warmup=\"auto\"", "run.warmup = auto"}) {
    SCOPED_TRACE(arg);
    const Scene s = parse("name = \"x\"\n[run]\nwarmup = 1e3\n", {arg});
    EXPECT_TRUE(s.run.warmup_auto);
  }
  // And back to a number over an "auto" in the file.
  const Scene n = parse("name = \"x\"\n[run]\nwarmup = \"auto\"\n", {"run.warmup=5e3"});
  EXPECT_FALSE(n.run.warmup_auto);
  EXPECT_DOUBLE_EQ(n.run.warmup, 5e3);
  const Scene m =
      parse("name = \"x\"\n", {"run.warmup=auto", "run.warmup_max=3e5", "run.steady_window=1e4"});
  EXPECT_TRUE(m.run.warmup_auto);
  EXPECT_DOUBLE_EQ(m.run.warmup_max, 3e5);
  EXPECT_DOUBLE_EQ(m.run.steady_window, 1e4);
}

TEST(SceneWarmup, OtherStringsAreRejectedNamingBothForms) {
  for (const char* v : {"\"Auto\"", "\"fast\"", "\"\"", "\"1e5\""}) {
    SCOPED_TRACE(v);
    expect_contains(error_of(std::string("name = \"x\"\n[run]\nwarmup = ") + v + "\n"),
                    {"scenes/test.toml: ", std::string("run.warmup = ") + v,
                     "neither a number nor \"auto\"", "allowed: a number >= 0 or \"auto\""});
  }
  EXPECT_EQ(error_of("name = \"x\"\n", {"run.warmup=automatic"}),
            "scenes/test.toml: run.warmup = \"automatic\" (from --set) is neither a number nor "
            "\"auto\"; allowed: a number >= 0 or \"auto\"");
}

TEST(SceneWarmup, WrongTypeNamesBothForms) {
  expect_contains(error_of("name = \"x\"\n[run]\nwarmup = true\n"),
                  {"scenes/test.toml: ", "run.warmup = true", "wrong type (a boolean)",
                   "allowed: a number >= 0 or \"auto\""});
  expect_contains(error_of("name = \"x\"\n[run]\nwarmup = [\"auto\"]\n"),
                  {"scenes/test.toml: ", "run.warmup = [", "wrong type (an array)",
                   "allowed: a number >= 0 or \"auto\""});
  expect_contains(error_of("name = \"x\"\n", {"run.warmup=-3"}),
                  {"scenes/test.toml: ", "run.warmup = -3 (from --set)", "out of range",
                   "allowed: a number >= 0 or \"auto\""});
  expect_contains(error_of("name = \"x\"\n", {"run.warmup=[1,"}),
                  {"scenes/test.toml: ", "--set run.warmup=[1,", "cannot read",
                   "allowed: a number >= 0 or \"auto\""});
}

TEST(SceneWarmup, AutoOnlyKeysAreNumbers) {
  expect_contains(error_of("name = \"x\"\n[run]\nwarmup = \"auto\"\nwarmup_max = \"auto\"\n"),
                  {"scenes/test.toml: ", "run.warmup_max = \"auto\"", "wrong type (a string)",
                   "allowed: a number, warmup_max > 0"});
  expect_contains(error_of("name = \"x\"\n[run]\nsteady_window = true\n"),
                  {"scenes/test.toml: ", "run.steady_window = true", "wrong type",
                   "allowed: a number, steady_window > 0"});
  expect_contains(error_of("name = \"x\"\n[run]\nwarmup = \"auto\"\n", {"run.warmup_max=0"}),
                  {"scenes/test.toml: ", "run.warmup_max = 0 (from --set)", "out of range",
                   "allowed: warmup_max > 0"});
  // Checked also when warmup is a number, where they are not used.
  expect_contains(error_of("name = \"x\"\n[run]\nwarmup = 10\nsteady_window = 0\n"),
                  {"scenes/test.toml: ", "run.steady_window = 0", "allowed: steady_window > 0"});
}

// ---- [stats] and [output] -------------------------------------------------------------------

TEST(SceneStats, EachMeanIsAccepted) {
  for (const char* m : {"bin_instantaneous", "bin_time_averaged", "channel_instantaneous"}) {
    SCOPED_TRACE(m);
    const Scene from_file = parse(std::string("name = \"x\"\n[stats]\nmean = \"") + m + "\"\n");
    EXPECT_EQ(name_of(from_file.stats.mean), m);
    EXPECT_EQ(name_of(parse("name = \"x\"\n", {std::string("stats.mean=") + m}).stats.mean), m);
  }
}

TEST(SceneStats, UnknownMeanListsTheThree) {
  const std::string three =
      "allowed: \"bin_instantaneous\", \"bin_time_averaged\" or \"channel_instantaneous\"";
  expect_contains(error_of("name = \"x\"\n[stats]\nmean = \"time_averaged\"\n"),
                  {"scenes/test.toml: ", "stats.mean = \"time_averaged\"", three});
  expect_contains(error_of("name = \"x\"\n[stats]\nmean = 1\n"),
                  {"scenes/test.toml: ", "stats.mean = 1", "wrong type (an integer)", three});
  expect_contains(error_of("name = \"x\"\n", {"stats.mean=bin"}),
                  {"scenes/test.toml: ", "stats.mean = \"bin\" (from --set)", three});
}

TEST(SceneStats, IntegersMustBeIntegers) {
  expect_contains(error_of("name = \"x\"\n[stats]\nbins = 18.0\n"),
                  {"scenes/test.toml: ", "stats.bins = 18.0", "wrong type",
                   "a floating-point number", "allowed: an integer, 1 <= bins <= 1000"});
  expect_contains(error_of("name = \"x\"\n[stats]\nblocks = \"20\"\n"),
                  {"scenes/test.toml: ", "stats.blocks = \"20\"", "wrong type (a string)",
                   "allowed: an integer, 2 <= blocks <= 10000"});
  expect_contains(error_of("name = \"x\"\n", {"stats.u_hist_bins=1e2"}),
                  {"scenes/test.toml: ", "stats.u_hist_bins = 1e2 (from --set)", "wrong type",
                   "allowed: an integer, 3 <= u_hist_bins <= 10001"});
  expect_contains(error_of("name = \"x\"\n[stats]\ncx_hist_bins = true\n"),
                  {"scenes/test.toml: ", "stats.cx_hist_bins = true", "wrong type (a boolean)",
                   "allowed: an integer, 3 <= cx_hist_bins <= 100001"});
}

TEST(SceneStats, RealsMustBeNumbers) {
  expect_contains(error_of("name = \"x\"\n[stats]\nu_hist_max = \"8\"\n"),
                  {"scenes/test.toml: ", "stats.u_hist_max = \"8\"", "wrong type (a string)",
                   "allowed: a number, u_hist_max > 0"});
  expect_contains(error_of("name = \"x\"\n[stats]\ncx_min = \"auto\"\n"),
                  {"scenes/test.toml: ", "stats.cx_min = \"auto\"", "wrong type",
                   "allowed: a number, cx_min = cx_max = 0 (automatic range) or cx_min < cx_max"});
  expect_contains(error_of("name = \"x\"\n[stats]\npair_range = [20]\n"),
                  {"scenes/test.toml: ", "stats.pair_range = [20]", "wrong type (an array)",
                   "allowed: a number, pair_range > 0"});
  expect_contains(error_of("name = \"x\"\n[output]\ntrajectory_every = \"never\"\n"),
                  {"scenes/test.toml: ", "output.trajectory_every = \"never\"", "wrong type",
                   "allowed: a number, trajectory_every >= 0 (0 = no trajectory)"});
  expect_contains(error_of("name = \"x\"\n[output]\ncheckpoint_every = false\n"),
                  {"scenes/test.toml: ", "output.checkpoint_every = false", "wrong type",
                   "allowed: a number, checkpoint_every >= 0 (0 = no checkpoints)"});
}

TEST(SceneStats, RangeLimitsAreInclusive) {
  const Scene lo = parse(
      "name = \"x\"\n[stats]\nbins = 1\nu_hist_bins = 3\ncx_hist_bins = 3\nblocks = 2\n"
      "[output]\ntrajectory_every = 0\ncheckpoint_every = 0\n");
  EXPECT_EQ(lo.stats.bins, 1);
  EXPECT_EQ(lo.stats.u_hist_bins, 3);
  EXPECT_EQ(lo.stats.cx_hist_bins, 3);
  EXPECT_EQ(lo.stats.blocks, 2);
  EXPECT_DOUBLE_EQ(lo.output.trajectory_every, 0.0);
  EXPECT_DOUBLE_EQ(lo.output.checkpoint_every, 0.0);
  const Scene hi = parse(
      "name = \"x\"\n[stats]\nbins = 1000\nu_hist_bins = 10001\ncx_hist_bins = 100001\n"
      "blocks = 10000\n");
  EXPECT_EQ(hi.stats.bins, 1000);
  EXPECT_EQ(hi.stats.u_hist_bins, 10001);
  EXPECT_EQ(hi.stats.cx_hist_bins, 100001);
  EXPECT_EQ(hi.stats.blocks, 10000);
}

TEST(SceneStats, CxRange) {
  // Both 0, or neither given: automatic.
  const Scene zero = parse("name = \"x\"\n[stats]\ncx_min = 0\ncx_max = 0\n");
  EXPECT_DOUBLE_EQ(zero.stats.cx_min, 0.0);
  EXPECT_DOUBLE_EQ(zero.stats.cx_max, 0.0);
  // A fixed range, negative values included.
  const Scene fixed = parse("name = \"x\"\n[stats]\ncx_min = -3\ncx_max = -1.5\n");
  EXPECT_DOUBLE_EQ(fixed.stats.cx_min, -3.0);
  EXPECT_DOUBLE_EQ(fixed.stats.cx_max, -1.5);
  // Only one given: the other stays 0 (a range [0, 5] here; automatic for cx_min alone, as
  // cx_max = 0 <= cx_min).
  EXPECT_DOUBLE_EQ(parse("name = \"x\"\n[stats]\ncx_max = 5\n").stats.cx_max, 5.0);
  EXPECT_DOUBLE_EQ(parse("name = \"x\"\n[stats]\ncx_min = 3\n").stats.cx_min, 3.0);
  // Both given, empty or reversed: refused, naming cx_max.
  const std::string allowed = "allowed: cx_min = cx_max = 0 (automatic range) or cx_min < cx_max";
  EXPECT_EQ(error_of("name = \"x\"\n[stats]\ncx_min = 5\ncx_max = 2\n"),
            "scenes/test.toml: stats.cx_max = 2 is not above stats.cx_min = 5; " + allowed);
  expect_contains(error_of("name = \"x\"\n[stats]\ncx_min = 1.5\ncx_max = 1.5\n"),
                  {"scenes/test.toml: ", "stats.cx_max = 1.5", "stats.cx_min = 1.5", allowed});
  expect_contains(error_of("name = \"x\"\n[stats]\ncx_min = 0\ncx_max = -1\n"),
                  {"scenes/test.toml: ", "stats.cx_max = -1", allowed});
  // From --set too, and --set can repair it.
  expect_contains(error_of("name = \"x\"\n[stats]\ncx_min = 2\n", {"stats.cx_max=1"}),
                  {"scenes/test.toml: ", "stats.cx_max = 1 (from --set)", allowed});
  EXPECT_DOUBLE_EQ(
      parse("name = \"x\"\n[stats]\ncx_min = 5\ncx_max = 2\n", {"stats.cx_max=9"}).stats.cx_max,
      9.0);
}

TEST(SceneStats, PairResolutionMustBeBelowPairRange) {
  const std::string allowed = "allowed: 0 < pair_resolution < pair_range";
  EXPECT_EQ(
      error_of("name = \"x\"\n[stats]\npair_range = 2\npair_resolution = 2\n"),
      "scenes/test.toml: stats.pair_resolution = 2 is not below stats.pair_range = 2; " + allowed);
  expect_contains(
      error_of("name = \"x\"\n[stats]\npair_resolution = 25\n"),
      {"scenes/test.toml: ", "stats.pair_resolution = 25", "stats.pair_range = 20", allowed});
  // The default resolution against a small range: the message says it is the default.
  expect_contains(error_of("name = \"x\"\n[stats]\npair_range = 0.05\n"),
                  {"scenes/test.toml: ", "stats.pair_resolution (default 0.1) is not below",
                   "stats.pair_range = 0.05", allowed});
  expect_contains(error_of("name = \"x\"\n", {"stats.pair_resolution=30"}),
                  {"scenes/test.toml: ", "stats.pair_resolution = 30 (from --set)", allowed});
  const Scene s = parse("name = \"x\"\n[stats]\npair_range = 1\npair_resolution = 0.999\n");
  EXPECT_DOUBLE_EQ(s.stats.pair_resolution, 0.999);
}

TEST(SceneStats, UnknownKeyWithSuggestion) {
  expect_contains(error_of("name = \"x\"\n[stats]\nbin = 18\n"),
                  {"scenes/test.toml: ", "unknown key stats.bin", "did you mean stats.bins?",
                   "allowed keys in [stats]: bins, mean, u_hist_bins, u_hist_max, cx_hist_bins, "
                   "cx_min, cx_max, pair_range, pair_resolution, pair_every, blocks"});
  expect_contains(error_of("name = \"x\"\n[stats]\npair_resolutoin = 0.2\n"),
                  {"scenes/test.toml: ", "unknown key stats.pair_resolutoin",
                   "did you mean stats.pair_resolution?", "allowed keys in [stats]"});
  // A key under the wrong header points to its section.
  expect_contains(error_of("name = \"x\"\n[stats]\nwarmup_max = 1e5\n"),
                  {"scenes/test.toml: ", "unknown key stats.warmup_max",
                   "did you mean run.warmup_max?", "allowed keys in [stats]"});
  expect_contains(error_of("name = \"x\"\n[output]\ncheckpiont_every = 60\n"),
                  {"scenes/test.toml: ", "unknown key output.checkpiont_every",
                   "did you mean output.checkpoint_every?",
                   "allowed keys in [output]: trajectory_every, checkpoint_every"});
  expect_contains(error_of("name = \"x\"\n", {"stats.bisn=9"}),
                  {"scenes/test.toml: ", "--set stats.bisn=9", "did you mean stats.bins?",
                   "allowed keys in [stats]"});
  expect_contains(
      error_of("name = \"x\"\n[stast]\nbins = 9\n"),
      {"scenes/test.toml: ", "unknown section [stast]", "did you mean [stats]?",
       "allowed sections: [system], [collisions], [run], [stats], [output], [render], [movie]"});
}

TEST(SceneStats, OverridesOfStatsAndOutput) {
  const Scene s =
      parse("name = \"x\"\n",
            {"stats.bins=9", "stats.u_hist_max=4.5", "stats.cx_min=-1", "stats.cx_max=4",
             "output.trajectory_every=0.25", "output.checkpoint_every=0"});
  EXPECT_EQ(s.stats.bins, 9);
  EXPECT_DOUBLE_EQ(s.stats.u_hist_max, 4.5);
  EXPECT_DOUBLE_EQ(s.stats.cx_min, -1.0);
  EXPECT_DOUBLE_EQ(s.stats.cx_max, 4.0);
  EXPECT_DOUBLE_EQ(s.output.trajectory_every, 0.25);
  EXPECT_DOUBLE_EQ(s.output.checkpoint_every, 0.0);
  expect_contains(error_of("name = \"x\"\n", {"stats.bins=0"}),
                  {"scenes/test.toml: ", "stats.bins = 0 (from --set)", "out of range",
                   "allowed: an integer, 1 <= bins <= 1000"});
  expect_contains(error_of("name = \"x\"\n", {"output.checkpoint_every=-1"}),
                  {"scenes/test.toml: ", "output.checkpoint_every = -1 (from --set)",
                   "allowed: checkpoint_every >= 0"});
  expect_contains(error_of("name = \"x\"\nstats = 1\n"),
                  {"scenes/test.toml: ", "stats = 1", "allowed: a section [stats]", "bins"});
}

// ---- [render] --------------------------------------------------------------------------------

TEST(SceneRender, DefaultsAreNoFramesAt1080p) {
  const Scene s = parse("name = \"x\"\n");
  EXPECT_DOUBLE_EQ(s.render.every, 0.0);
  EXPECT_EQ(s.render.frame.width, 1920);
  EXPECT_EQ(s.render.frame.height, 1080);
  EXPECT_EQ(name_of(s.render.frame.field), "ux");
  EXPECT_EQ(name_of(s.render.frame.colormap), "auto");
  EXPECT_TRUE(s.render.frame.range_auto);
  EXPECT_EQ(name_of(s.render.frame.backend), "auto");
}

TEST(SceneRender, EveryKeyIsRead) {
  const Scene s = parse(R"(name = "x"
[render]
every = 2.5
width = 640
height = 360
color_by = "density"
colormap = "coolwarm"
range = [0.1, 0.8]
gl = "osmesa"
)");
  EXPECT_DOUBLE_EQ(s.render.every, 2.5);
  EXPECT_EQ(s.render.frame.width, 640);
  EXPECT_EQ(s.render.frame.height, 360);
  EXPECT_EQ(name_of(s.render.frame.field), "density");
  EXPECT_EQ(name_of(s.render.frame.colormap), "coolwarm");
  EXPECT_FALSE(s.render.frame.range_auto);
  EXPECT_DOUBLE_EQ(s.render.frame.range_lo, 0.1);
  EXPECT_DOUBLE_EQ(s.render.frame.range_hi, 0.8);
  EXPECT_EQ(name_of(s.render.frame.backend), "osmesa");
}

TEST(SceneRender, OverridesIncludingRangeAsListOrAuto) {
  const Scene s = parse("name = \"x\"\n[render]\nrange = [0, 1]\n",
                        {"render.every=5", "render.color_by=speed", "render.range=auto"});
  EXPECT_DOUBLE_EQ(s.render.every, 5.0);
  EXPECT_EQ(name_of(s.render.frame.field), "speed");
  EXPECT_TRUE(s.render.frame.range_auto);
  const Scene t = parse("name = \"x\"\n", {"render.range=[-2, 3]"});
  EXPECT_FALSE(t.render.frame.range_auto);
  EXPECT_DOUBLE_EQ(t.render.frame.range_lo, -2.0);
  EXPECT_DOUBLE_EQ(t.render.frame.range_hi, 3.0);
}

TEST(SceneRender, BadValuesNameKeyAndAllowed) {
  expect_contains(error_of("name = \"x\"\n[render]\nwidth = 8\n"),
                  {"scenes/test.toml: ", "render.width = 8", "out of range",
                   "an integer, 16 <= width <= 8192"});
  expect_contains(error_of("name = \"x\"\n", {"render.height=9000"}),
                  {"render.height = 9000 (from --set)", "16 <= height <= 8192"});
  expect_contains(error_of("name = \"x\"\n[render]\nevery = -1\n"),
                  {"render.every = -1", "every >= 0 (0 = no frames)"});
  expect_contains(error_of("name = \"x\"\n[render]\ncolor_by = \"vx\"\n"),
                  {"render.color_by = \"vx\"", "is not a field",
                   "\"ux\", \"uy\", \"speed\", \"cx\" or \"density\""});
  expect_contains(error_of("name = \"x\"\n[render]\ncolormap = \"jet\"\n"),
                  {"render.colormap = \"jet\"", "\"auto\", \"viridis\" or \"coolwarm\""});
  expect_contains(error_of("name = \"x\"\n[render]\ngl = \"vulkan\"\n"),
                  {"render.gl = \"vulkan\"", "\"auto\", \"osmesa\" or \"egl\""});
  for (const char* bad : {"[1, 0]", "[1]", "[0, \"a\"]", "\"fixed\"", "3"}) {
    const std::string m = error_of(std::string("name = \"x\"\n[render]\nrange = ") + bad + "\n");
    expect_contains(m, {"scenes/test.toml: ", "render.range = ", "\"auto\" or [lo, hi]"});
  }
  expect_contains(error_of("name = \"x\"\n[render]\nrange = [1, 0]\n"), {"not increasing"});
  expect_contains(
      error_of("name = \"x\"\n[render]\nfps = 3\n"),
      {"unknown key render.fps",
       "allowed keys in [render]: every, frames, width, height, color_by, colormap, range, gl"});
  expect_contains(error_of("name = \"x\"\n[render]\nframes = 3\n"),
                  {"render.frames = 3", "true or false"});
}

TEST(SceneRender, FramesFalseNeedsAMovie) {
  EXPECT_TRUE(parse("name = \"x\"\n").render.frames);
  expect_contains(error_of("name = \"x\"\n[render]\nevery = 1\nframes = false\n"),
                  {"render.frames = false", "nowhere to go without a movie",
                   "frames = true, or movie.enabled = true"});
  const Scene s =
      parse("name = \"x\"\n[render]\nevery = 1\nframes = false\n[movie]\nenabled = true\n");
  EXPECT_FALSE(s.render.frames);
  EXPECT_TRUE(s.movie.enabled);
}

TEST(SceneRender, CamerasSpaceTimeAndPanelsWithTheirDefaults) {
  const Scene d = parse("name = \"x\"\n");
  EXPECT_EQ(name_of(d.render.frame.camera.kind), "channel");
  EXPECT_FALSE(d.render.x_range_set);
  EXPECT_FALSE(d.render.comoving);
  EXPECT_EQ(d.render.comoving_bins.lo, 1);
  EXPECT_EQ(d.render.comoving_bins.hi, 18);  // all of stats.bins
  EXPECT_EQ(d.render.spacetime_bins.hi, 18);
  EXPECT_FALSE(d.render.spacetime_range_auto);  // the whole range of area fractions
  EXPECT_EQ(d.render.spacetime_range_lo, 0.0);
  EXPECT_EQ(d.render.spacetime_range_hi, 0.9069);
  EXPECT_EQ(d.render.window, 50);
  EXPECT_TRUE(d.render.panels.empty());
  const Scene s = parse(R"(name = "x"
[stats]
bins = 10
[render]
every = 1
camera = "wall"
x_range = [5, 25]
wall = "top"
wall_depth = 4.5
comoving = true
comoving_bins = [5, 6]
bin_lines = true
spacetime = true
spacetime_bins = [4, 7]
spacetime_columns = 80
spacetime_range = "auto"
window = 20
[[render.panels]]
kind = "pdf_ux"
bins = [1, 5]
[[render.panels]]
kind = "nu"
at = [0.1, 0.2, 0.3, 0.4]
[[render.panels]]
kind = "T"
)");
  EXPECT_EQ(name_of(s.render.frame.camera.kind), "wall");
  EXPECT_DOUBLE_EQ(s.render.frame.camera.x0, 5);
  EXPECT_DOUBLE_EQ(s.render.frame.camera.x1, 25);
  EXPECT_EQ(name_of(s.render.frame.camera.wall), "top");
  EXPECT_DOUBLE_EQ(s.render.frame.camera.wall_depth, 4.5);
  EXPECT_EQ(s.render.comoving_bins.lo, 5);
  EXPECT_EQ(s.render.comoving_bins.hi, 6);
  EXPECT_TRUE(s.render.frame.bin_lines);
  EXPECT_FALSE(s.render.frame.bin_numbers);
  EXPECT_EQ(s.render.spacetime_bins.lo, 4);
  EXPECT_EQ(s.render.spacetime_columns, 80);
  EXPECT_TRUE(s.render.spacetime_range_auto);
  EXPECT_EQ(s.render.window, 20);
  ASSERT_EQ(s.render.panels.size(), 3u);
  EXPECT_EQ(name_of(s.render.panels[0].kind), "pdf_ux");
  EXPECT_EQ(s.render.panels[0].bins, (std::vector<int>{1, 5}));
  EXPECT_TRUE(s.render.panels[0].at_auto);
  EXPECT_FALSE(s.render.panels[1].at_auto);
  EXPECT_DOUBLE_EQ(s.render.panels[1].at[3], 0.4);
  EXPECT_EQ(name_of(s.render.panels[2].kind), "T");
  EXPECT_FALSE(s.render.comoving_velocity.has_value());  // absent: the mean c_x moves it
  // --set takes the same values, panels too.
  const Scene o =
      parse("name = \"x\"\n", {"render.every=1", "render.camera=window", "render.x_range=[0, 10]",
                               "render.panels=[{kind=\"pdf_uy\", bins=[9]}]"});
  EXPECT_EQ(name_of(o.render.frame.camera.kind), "window");
  ASSERT_EQ(o.render.panels.size(), 1u);
  EXPECT_EQ(o.render.panels[0].bins, std::vector<int>{9});
}

TEST(SceneRender, ComovingVelocityIsAFiniteNumberOrAbsent) {
  const Scene s =
      parse("name = \"x\"\n[render]\nevery = 1\ncomoving = true\ncomoving_velocity = -3\n");
  ASSERT_TRUE(s.render.comoving_velocity.has_value());
  EXPECT_EQ(*s.render.comoving_velocity, -3.0);  // an integer is a number too
  const Scene o = parse("name = \"x\"\n", {"render.comoving_velocity=106.9"});
  EXPECT_DOUBLE_EQ(*o.render.comoving_velocity, 106.9);
  const std::string n = "name = \"x\"\n[render]\nevery = 1\n";
  expect_contains(error_of(n + "comoving_velocity = inf\n"),
                  {"render.comoving_velocity = inf", "is out of range", "a finite number"});
  expect_contains(error_of(n + "comoving_velocity = \"waves\"\n"),
                  {"render.comoving_velocity = \"waves\"", "wrong type", "a finite number"});
}

TEST(SceneRender, TheNuAlongXPanelTakesNoBins) {
  const Scene s = parse(
      "name = \"x\"\n[render]\nevery = 1\n"
      "panels = [{kind = \"nu_x\", at = [0, 0.7, 1, 0.3]}, {kind = \"nu\"}]\n");
  ASSERT_EQ(s.render.panels.size(), 2u);
  EXPECT_EQ(s.render.panels[0].kind, PanelKind::nu_x);
  EXPECT_EQ(name_of(s.render.panels[0].kind), "nu_x");
  expect_contains(error_of("name = \"x\"\n[render]\nevery = 1\n"
                           "panels = [{kind = \"nu_x\", bins = [1]}]\n"),
                  {"render.panels[0] has bins, but a nu_x profile spans all bins"});
}

TEST(SceneRender, BadCamerasBandsAndPanelsNameKeyAndAllowed) {
  const std::string n = "name = \"x\"\n[render]\nevery = 1\n";
  expect_contains(error_of(n + "camera = \"zoom\"\n"),
                  {"scenes/test.toml: ", "render.camera = \"zoom\"", "is not a camera",
                   "\"channel\", \"window\" or \"wall\""});
  expect_contains(error_of(n + "camera = \"window\"\n"),
                  {"render.x_range is missing", "render.camera = \"window\" needs it"});
  expect_contains(error_of(n + "camera = \"window\"\nx_range = [0, 100]\n"),
                  {"render.x_range = [0, 100]", "longer than the channel (L = 40.72)"});
  expect_contains(error_of(n + "camera = \"window\"\nx_range = [5, 5]\n"),
                  {"render.x_range = [5, 5]", "not increasing"});
  expect_contains(
      error_of(n + "camera = \"wall\"\nx_range = [0, 9]\n", {"system.boundary_y=periodic"}),
      {"render.camera = \"wall\"", "this channel has none"});
  expect_contains(error_of(n + "wall = \"left\"\n"),
                  {"render.wall = \"left\"", "\"bottom\" or \"top\""});
  expect_contains(error_of(n + "wall_depth = 40\n"),
                  {"render.wall_depth = 40", "deeper than the channel is wide"});
  expect_contains(error_of(n + "comoving_bins = [0, 3]\n"),
                  {"render.comoving_bins = [0, 3]", "not a band of bins", "stats.bins = 18"});
  expect_contains(error_of(n + "spacetime_bins = [5, 19]\n"),
                  {"render.spacetime_bins = [5, 19]", "1 <= lo <= hi <= stats.bins"});
  expect_contains(error_of(n + "spacetime_bins = [2.5, 3]\n"), {"not an integer"});
  expect_contains(error_of(n + "spacetime_columns = 1\n"), {"render.spacetime_columns = 1"});
  expect_contains(error_of(n + "spacetime_range = [0.5, 0.2]\n"),
                  {"render.spacetime_range = [0.5, 0.2]", "\"auto\" or [lo, hi]"});
  expect_contains(error_of(n + "spacetime_range = \"wide\"\n"), {"render.spacetime_range"});
  expect_contains(error_of("name = \"x\"\n[render]\nspacetime = true\n"),
                  {"render.spacetime = true", "needs frames", "render.every > 0"});
  expect_contains(error_of("name = \"x\"\n[render]\npanels = [{kind = \"Ux\"}]\n"),
                  {"render.panels = ", "needs frames", "render.every > 0"});
  expect_contains(error_of(n + "panels = [{kind = \"pdf\"}]\n"),
                  {"render.panels[0] has kind = \"pdf\", not a panel kind", "\"pdf_ux\""});
  expect_contains(error_of(n + "panels = [{kind = \"pdf_ux\"}]\n"),
                  {"render.panels[0] has no bins", "1 to 6 distinct integers"});
  expect_contains(error_of(n + "panels = [{kind = \"Ux\"}, {kind = \"pdf_ux\", bins = [30]}]\n"),
                  {"render.panels[1] has bins = [30]", "stats.bins = 18"});
  expect_contains(error_of(n + "panels = [{kind = \"T\", bins = [1]}]\n"),
                  {"render.panels[0] has bins, but a T profile spans all bins"});
  expect_contains(error_of(n + "panels = [{kind = \"T\", where = 1}]\n"),
                  {"render.panels[0] has the unknown key where", "keys kind, bins, at"});
  expect_contains(error_of(n + "panels = [{kind = \"T\", at = [0.9, 0, 0.2, 0.5]}]\n"),
                  {"render.panels[0] has at = [0.9, 0, 0.2, 0.5]", "x + w <= 1"});
  expect_contains(error_of(n + "panels = [3]\n"), {"render.panels[0] is an integer, not a table"});
  expect_contains(error_of("name = \"x\"\n", {"render.every=1", "render.panels=[{kind=\"X\"}]"}),
                  {"render.panels[0] (from --set) has kind = \"X\""});
}

// ---- [movie] ---------------------------------------------------------------------------------

TEST(SceneMovie, DefaultsAreOffAt30FpsCrf28Superfast) {
  const Scene s = parse("name = \"x\"\n");
  EXPECT_FALSE(s.movie.enabled);
  EXPECT_EQ(s.movie.fps, 30);
  EXPECT_EQ(s.movie.crf, 28);
  EXPECT_EQ(s.movie.preset, "superfast");
}

TEST(SceneMovie, ValuesFromFileAndOverrides) {
  const Scene s = parse(
      "name = \"x\"\n[render]\nevery = 2\n[movie]\nenabled = true\nfps = 12\ncrf = 30\n"
      "preset = \"medium\"\n");
  EXPECT_TRUE(s.movie.enabled);
  EXPECT_EQ(s.movie.fps, 12);
  EXPECT_EQ(s.movie.crf, 30);
  EXPECT_EQ(s.movie.preset, "medium");
  const Scene t =
      parse("name = \"x\"\n", {"render.every=1", "movie.enabled=true", "movie.preset=ultrafast"});
  EXPECT_TRUE(t.movie.enabled);
  EXPECT_EQ(t.movie.preset, "ultrafast");
}

TEST(SceneMovie, BadValuesNameKeyAndAllowed) {
  expect_contains(error_of("name = \"x\"\n[render]\nevery = 1\n[movie]\nenabled = 1\n"),
                  {"scenes/test.toml: ", "movie.enabled = 1", "wrong type", "true or false"});
  expect_contains(error_of("name = \"x\"\n[movie]\nfps = 0\n"),
                  {"movie.fps = 0", "out of range", "1 <= fps <= 240"});
  expect_contains(error_of("name = \"x\"\n", {"movie.crf=52"}),
                  {"movie.crf = 52 (from --set)", "0 <= crf <= 51"});
  expect_contains(error_of("name = \"x\"\n[movie]\npreset = \"quick\"\n"),
                  {"movie.preset = \"quick\"", "is not an x264 preset", "\"veryfast\""});
  // A movie is made from [render]'s frames: enabling it without frames is a mistake to report.
  expect_contains(error_of("name = \"x\"\n[movie]\nenabled = true\n"),
                  {"movie.enabled = true", "needs frames", "render.every > 0"});
  expect_contains(error_of("name = \"x\"\n[movie]\nfsp = 10\n"),
                  {"unknown key movie.fsp", "allowed keys in [movie]: enabled, fps, crf, preset"});
}

// ---- wrong types -----------------------------------------------------------------------------

TEST(SceneType, ParticlesMustBeAnInteger) {
  expect_contains(error_of("name = \"x\"\n[system]\nparticles = 900.0\n"),
                  {"scenes/test.toml: ", "system.particles = 900.0", "wrong type",
                   "a floating-point number", "allowed: an integer, 1 <= particles"});
}

TEST(SceneType, EachKindOfMismatchIsReported) {
  expect_contains(error_of("name = \"x\"\n[collisions]\ne_n = \"0.9\"\n"),
                  {"scenes/test.toml: ", "collisions.e_n = \"0.9\"", "wrong type (a string)",
                   "allowed: a number, 0 < e_n <= 1"});
  expect_contains(
      error_of("name = \"x\"\n[system]\nseed = 1.5\n"),
      {"scenes/test.toml: ", "system.seed = 1.5", "wrong type", "an integer, seed >= 0"});
  expect_contains(error_of("name = \"x\"\n[system]\nboundary_y = true\n"),
                  {"scenes/test.toml: ", "system.boundary_y = true", "wrong type (a boolean)",
                   "\"walls\" or \"periodic\""});
  expect_contains(error_of("name = 5\n"),
                  {"scenes/test.toml: ", "name = 5", "wrong type", "letters, digits"});
  expect_contains(error_of("name = \"x\"\n[run]\nsample = [1, 2]\n"),
                  {"scenes/test.toml: ", "run.sample = [", "wrong type (an array)", "sample > 0"});
}

TEST(SceneType, SectionMustBeATable) {
  expect_contains(error_of("name = \"x\"\nsystem = 5\n"),
                  {"scenes/test.toml: ", "system = 5", "an integer", "allowed: a section [system]",
                   "particles"});
}

// ---- unknown sections and keys ------------------------------------------------------------------

TEST(SceneUnknown, SectionWithSuggestion) {
  const std::string m = error_of("name = \"x\"\n[sytem]\nparticles = 9\n");
  expect_contains(m, {"scenes/test.toml: ", "unknown section [sytem]", "did you mean [system]?",
                      "allowed sections: [system], [collisions], [run]"});
}

TEST(SceneUnknown, FarSectionGetsNoSuggestion) {
  const std::string m = error_of("name = \"x\"\n[graphics]\nwidth = 9\n");
  expect_contains(m, {"scenes/test.toml: ", "unknown section [graphics]", "allowed sections:"});
  expect_lacks(m, "did you mean");
}

TEST(SceneUnknown, KeyWithSuggestion) {
  // A swapped pair of letters is one edit.
  expect_contains(error_of("name = \"x\"\n[system]\npartilces = 900\n"),
                  {"scenes/test.toml: ", "unknown key system.partilces",
                   "did you mean system.particles?", "allowed keys in [system]: particles, width"});
  expect_contains(error_of("name = \"x\"\n[run]\nsample_evry = 1\n"),
                  {"unknown key run.sample_evry", "did you mean run.sample_every?"});
}

TEST(SceneUnknown, KeyInTheWrongSectionPointsToItsSection) {
  expect_contains(error_of("name = \"x\"\n[system]\ne_n = 0.9\n"),
                  {"scenes/test.toml: ", "unknown key system.e_n", "did you mean collisions.e_n?",
                   "allowed keys in [system]"});
  expect_contains(error_of("name = \"x\"\nparticles = 900\n"),
                  {"scenes/test.toml: ", "unknown key particles", "did you mean system.particles?",
                   "allowed at the top level: name, [system]"});
}

TEST(SceneUnknown, FarKeyGetsNoSuggestion) {
  const std::string m = error_of("name = \"x\"\n[collisions]\nfriction = 0.3\n");
  expect_contains(m, {"scenes/test.toml: ", "unknown key collisions.friction",
                      "allowed keys in [collisions]: e_n, e_w, beta_w, tc"});
  expect_lacks(m, "did you mean");
}

TEST(SceneUnknown, NestedTableIsAnUnknownKey) {
  expect_contains(error_of("name = \"x\"\n[system.walls]\ne = 1\n"),
                  {"scenes/test.toml: ", "unknown key system.walls", "allowed keys in [system]"});
}

// ---- name ---------------------------------------------------------------------------------------

TEST(SceneName, MissingNameIsAnError) {
  expect_contains(error_of("[system]\nparticles = 900\n"),
                  {"scenes/test.toml: ", "name is missing", "allowed: 1 to 128 letters",
                   "name = \"plug-formation\""});
}

TEST(SceneName, NamesThatAreNotSafeDirectoryNamesAreRejected) {
  // Also what a shell or a command line would take for an option, and what no folder can be.
  const std::string long_name(129, 'a');
  for (const std::string bad : {"a b", "..", ".", "", "x/y", "renders/../x", "-rf", "--out",
                                ".hidden", "_x", long_name.c_str()}) {
    SCOPED_TRACE(bad);
    expect_contains(error_of("name = \"" + bad + "\"\n"),
                    {"scenes/test.toml: ", "name = \"", "is not a valid name", "letters, digits",
                     "starting with a letter or a digit"});
  }
  EXPECT_EQ(parse("name = \"A-z_0.9\"\n").name, "A-z_0.9");
  EXPECT_EQ(parse("name = \"" + std::string(128, 'b') + "\"\n").name.size(), 128u);
  // From --set too.
  expect_contains(error_of("name = \"x\"\n", {"name=--out"}),
                  {"name = \"--out\" (from --set)", "is not a valid name"});
}

// ---- syntax -------------------------------------------------------------------------------------

TEST(SceneSyntax, ReportsLineAndColumn) {
  const std::string m = error_of("name = \"x\"\n[system]\nparticles = = 3\n");
  expect_contains(m, {"scenes/test.toml:3:", "TOML syntax error"});
  const std::regex where(R"(^scenes/test\.toml:3:(\d+): TOML syntax error: .+)");
  EXPECT_TRUE(std::regex_search(m, where)) << m;
}

// toml++ descends once per level of nesting and overflowed its stack on a header 50000 levels
// deep (a 100 kB file) and on a dotted key 100000 deep: the nesting is measured before it parses.
std::string repeated(const std::string& unit, int times, const std::string& glue = "") {
  std::string out;
  for (int i = 0; i < times; ++i) out += (i ? glue : "") + unit;
  return out;
}

TEST(SceneSyntax, DeepNestingIsAnErrorBeforeTheParserSeesIt) {
  const std::string header = "name = \"x\"\n[" + repeated("a", 50000, ".") + "]\nb = 1\n";
  const std::string dotted = "name = \"x\"\n" + repeated("a", 100000, ".") + " = 1\n";
  const std::string arrays = "name = \"x\"\nv = " + repeated("[", 50000) + "\n";
  const std::string tables = "name = \"x\"\nv = " + repeated("{a = ", 50000) + "1\n";
  const std::string array_tables = "name = \"x\"\n[[" + repeated("a", 50000, ".") + "]]\n";
  for (const std::string* text : {&header, &dotted, &arrays, &tables, &array_tables}) {
    const std::string m = error_of(*text);
    expect_contains(
        m, {"scenes/test.toml:2: nested more than 100 levels deep", "a scene needs only a few"});
  }
  // Just below the limit, the parser gets the file (and finds an unknown section).
  expect_contains(error_of("name = \"x\"\n[" + repeated("a", 99, ".") + "]\nb = 1\n"),
                  {"unknown section [a]"});
  // Strings and comments do not count, nor do the dots of numbers.
  expect_contains(error_of("name = \"x\"\n# " + repeated("[a.", 300) + "\nv = \"" +
                           repeated("[{a.", 300) + "\"\nw = '''" + repeated("[[.", 300) +
                           "'''\nu = [" + repeated("1.5", 300, ", ") + "]\n"),
                  {"unknown key "});
  // --set values too.
  expect_contains(error_of("name = \"x\"\n", {"collisions.e_n=" + repeated("[", 1000)}),
                  {"--set collisions.e_n=", "nested more than 100 levels deep"});
}

TEST(SceneSyntax, DuplicateKeyIsASyntaxError) {
  expect_contains(error_of("name = \"x\"\n[collisions]\ne_n = 0.9\ne_n = 0.8\n"),
                  {"scenes/test.toml:4:", "TOML syntax error"});
}

// ---- geometry -----------------------------------------------------------------------------------

TEST(SceneGeometry, ChannelShorterThanThreeDiameters) {
  // L = pi 10 / (4 0.5 31) = 0.51.
  expect_contains(
      error_of("name = \"x\"\n[system]\nparticles = 10\narea_fraction = 0.5\n"),
      {"scenes/test.toml: ", "system.area_fraction = 0.5", "L = pi N / (4 nu W) = 0.5067",
       "allowed: L >= 3, i.e. area_fraction <= 0.0844"});
}

TEST(SceneGeometry, ChannelsLongerThanABillionDiametersAreRefused) {
  // N = 2^31 - 1 at nu = 0.015 once reported a lattice that "holds only 1073741824" disks (a cap
  // of its own); the channel it asks for is 3.6e9 d long.
  const std::string m =
      error_of("name = \"x\"\n[system]\nparticles = 2147483647\narea_fraction = 0.015\n");
  expect_contains(m, {"system.area_fraction = 0.015", "gives a channel length L",
                      "longer than 1e+09 d", "allowed: area_fraction >= "});
  expect_lacks(m, "1073741824");
}

TEST(SceneGeometry, PeriodicWidthBelowThree) {
  expect_contains(
      error_of("name = \"x\"\n[system]\nboundary_y = \"periodic\"\nwidth = 2.5\nparticles = 10\n"),
      {"scenes/test.toml: ", "system.width = 2.5", "periodic",
       "allowed: width >= 3 when periodic"});
  // The same width is fine between walls.
  EXPECT_NO_THROW(
      parse("name = \"x\"\n[system]\nwidth = 2.5\nparticles = 10\narea_fraction = 0.2\n"));
}

TEST(SceneGeometry, LoneDiskInAPeriodicBox) {
  // Nothing to collide with: the run could never reach its collision target.
  expect_contains(
      error_of("name = \"x\"\n[system]\nboundary_y = \"periodic\"\nparticles = 1\nwidth = 5\n"
               "area_fraction = 0.01\n"),
      {"scenes/test.toml: ", "system.particles = 1", "allowed: particles >= 2 when"});
  // Between walls it bounces.
  EXPECT_NO_THROW(
      parse("name = \"x\"\n[system]\nparticles = 1\nwidth = 5\narea_fraction = 0.01\n"));
}

TEST(SceneGeometry, OverfullLatticeReportsTheAchievableAreaFraction) {
  const std::string m = error_of("name = \"x\"\n[system]\narea_fraction = 0.9\n");
  expect_contains(m, {"scenes/test.toml: ", "system.area_fraction = 0.9", "lattice holds only",
                      "allowed: area_fraction <= "});
  std::smatch match;
  ASSERT_TRUE(std::regex_search(m, match, std::regex(R"(area_fraction <= ([0-9.]+))"))) << m;
  const double limit = std::stod(match[1]);
  EXPECT_GT(limit, 0.5);
  EXPECT_LT(limit, 0.9);
  // The suggested value can be placed, and a little more cannot: it is the real limit.
  const auto with_nu = [](double nu) {
    return "name = \"x\"\n[system]\narea_fraction = " + std::to_string(nu) + "\n";
  };
  EXPECT_NO_THROW(parse(with_nu(limit)));
  EXPECT_THROW(parse(with_nu(limit + 0.002)), SceneError);
}

// ---- overrides ----------------------------------------------------------------------------------

TEST(SceneOverride, ValuesAreTomlValuesAppliedBeforeValidation) {
  const Scene s = parse("name = \"x\"\n[collisions]\ne_n = 1.5\n",
                        {"collisions.e_n=0.9", "system.boundary_y=\"periodic\"", "run.warmup=1e3",
                         "system.particles=400", "name=other"});
  EXPECT_DOUBLE_EQ(s.engine.e_n, 0.9);
  EXPECT_DOUBLE_EQ(s.engine.e_w, 0.9);  // follows the overridden e_n
  EXPECT_EQ(s.engine.boundary_y, BoundaryY::periodic);
  EXPECT_DOUBLE_EQ(s.run.warmup, 1000);
  EXPECT_EQ(s.engine.particles, 400);
  EXPECT_EQ(s.name, "other");
  EXPECT_EQ(s.overrides.size(), 5u);
  EXPECT_EQ(s.overrides[0], "collisions.e_n=0.9");
}

TEST(SceneOverride, BareWordIsAString) {
  EXPECT_EQ(parse("name = \"x\"\n", {"system.boundary_y=periodic"}).engine.boundary_y,
            BoundaryY::periodic);
  // Where a string is expected, a word that also reads as a number stays a string.
  EXPECT_EQ(parse("name = \"x\"\n", {"name=1e5"}).name, "1e5");
}

TEST(SceneOverride, LastOneWins) {
  EXPECT_DOUBLE_EQ(
      parse("name = \"x\"\n", {"collisions.e_n=0.9", "collisions.e_n=0.95"}).engine.e_n, 0.95);
}

TEST(SceneOverride, UnknownKeyNamesSet) {
  expect_contains(error_of("name = \"x\"\n", {"collisions.e_nn=0.9"}),
                  {"scenes/test.toml: ", "--set collisions.e_nn=0.9", "unknown key collisions.e_nn",
                   "did you mean collisions.e_n?", "allowed keys in [collisions]"});
  expect_contains(
      error_of("name = \"x\"\n", {"sytem.particles=10"}),
      {"--set sytem.particles=10", "unknown section [sytem]", "did you mean [system]?"});
  expect_contains(error_of("name = \"x\"\n", {"system=1"}),
                  {"--set system=1", "[system] is a section", "--set system.particles="});
}

TEST(SceneOverride, MalformedArgument) {
  expect_contains(error_of("name = \"x\"\n", {"collisions.e_n"}),
                  {"scenes/test.toml: ", "--set collisions.e_n", "expected section.key=value"});
  expect_contains(error_of("name = \"x\"\n", {"=0.9"}),
                  {"--set =0.9", "expected section.key=value"});
  expect_contains(error_of("name = \"x\"\n", {"collisions.e_n=[0.9,"}),
                  {"--set collisions.e_n=[0.9,", "cannot read", "allowed: 0 < e_n <= 1"});
  // A newline could smuggle in a second key.
  expect_contains(error_of("name = \"x\"\n", {"collisions.e_n=0.9\ne_w = 0.1"}),
                  {"--set", "one line"});
}

TEST(SceneOverride, BadValuesAreReportedAsComingFromSet) {
  EXPECT_EQ(
      error_of("name = \"x\"\n", {"collisions.e_n=2"}),
      "scenes/test.toml: collisions.e_n = 2 (from --set) is out of range; allowed: 0 < e_n <= 1");
  expect_contains(error_of("name = \"x\"\n", {"system.particles=900.0"}),
                  {"system.particles = 900.0 (from --set)", "wrong type", "an integer"});
  expect_contains(error_of("name = \"x\"\n", {"system.boundary_y=sideways"}),
                  {"system.boundary_y = \"sideways\" (from --set)", "\"walls\" or \"periodic\""});
}

// ---- files --------------------------------------------------------------------------------------

class SceneFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("gpf-test-scene-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    std::filesystem::permissions(dir_ / "locked.toml", std::filesystem::perms::owner_all, ec);
    std::filesystem::remove_all(dir_, ec);
  }
  std::filesystem::path write(const std::string& name, const std::string& text) {
    const auto p = dir_ / name;
    std::ofstream(p) << text;
    return p;
  }
  static std::string load_error(const std::filesystem::path& p) {
    try {
      load_scene(p);
    } catch (const SceneError& e) {
      return e.what();
    }
    ADD_FAILURE() << "no SceneError for " << p;
    return "";
  }
  std::filesystem::path dir_;
};

TEST_F(SceneFile, LoadsTextPathAndValues) {
  const auto p = write("good.toml", "name = \"good\"\n[system]\nparticles = 100\nwidth = 11\n");
  const Scene s = load_scene(p, {"collisions.e_n=0.99"});
  EXPECT_EQ(s.name, "good");
  EXPECT_EQ(s.path, p);
  EXPECT_EQ(s.text, "name = \"good\"\n[system]\nparticles = 100\nwidth = 11\n");
  EXPECT_EQ(s.engine.particles, 100);
  EXPECT_DOUBLE_EQ(s.engine.e_n, 0.99);
}

TEST_F(SceneFile, MissingFile) {
  const auto p = dir_ / "nope.toml";
  const std::string m = load_error(p);
  expect_contains(m, {p.string() + ": ", "not found"});
}

TEST_F(SceneFile, DirectoryIsNotAScene) {
  expect_contains(load_error(dir_), {dir_.string() + ": ", "is a directory"});
}

TEST_F(SceneFile, UnreadableFile) {
  const auto p = write("locked.toml", "name = \"x\"\n");
  std::filesystem::permissions(p, std::filesystem::perms::none);
  if (::access(p.c_str(), R_OK) != 0) {
    expect_contains(load_error(p), {p.string() + ": ", "cannot read", "Permission denied"});
  } else {
    // Root reads anything; a file that opens but fails to read stands in.
    if (!std::filesystem::exists("/proc/self/mem")) GTEST_SKIP() << "no /proc";
    expect_contains(load_error("/proc/self/mem"),
                    {"/proc/self/mem: ", "cannot read the scene file: Input/output error"});
  }
}

TEST_F(SceneFile, EndlessFileIsRefused) {
  if (!std::filesystem::exists("/dev/zero")) GTEST_SKIP() << "no /dev/zero";
  expect_contains(load_error("/dev/zero"), {"/dev/zero: ", "larger than"});
}

TEST_F(SceneFile, ErrorsInAFileNameThatFile) {
  const auto p = write("bad.toml", "name = \"x\"\n[collisions]\nbeta_w = 2\n");
  EXPECT_EQ(load_error(p),
            p.string() + ": collisions.beta_w = 2 is out of range; allowed: 0 <= beta_w <= 1");
}

}  // namespace
}  // namespace gpf

// ---- atomic writes (summary.json) ------------------------------------------------------------

namespace gpf {
namespace {

class AtomicFile : public SceneFile {};

TEST_F(AtomicFile, WritesAndReplacesLeavingNoTemporary) {
  const auto p = dir_ / "summary.json";
  write_file_atomically(p, "first");
  write_file_atomically(p, std::string("second\0binary", 13));
  std::ifstream in(p, std::ios::binary);
  const std::string got((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(got, std::string("second\0binary", 13));
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir_),
                          std::filesystem::directory_iterator()),
            1);
}

TEST_F(AtomicFile, FailureNamesThePath) {
  const auto p = dir_ / "missing-dir" / "summary.json";
  try {
    write_file_atomically(p, "x");
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    expect_contains(e.what(), {"cannot write " + p.string(), "No such file or directory"});
  }
  EXPECT_FALSE(std::filesystem::exists(dir_ / "missing-dir"));
}

}  // namespace
}  // namespace gpf
