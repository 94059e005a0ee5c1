// gpf run end to end: the built binary on tiny scenes in a temporary directory.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "h5md/h5md_reader.hpp"
#include "render/output/png_writer.hpp"

#include "cli_test_support.hpp"

namespace {

namespace fs = std::filesystem;
using gpf_test::MovieInfo;
using gpf_test::Outcome;
using gpf_test::probe_movie;
using gpf_test::read_json;
using gpf_test::read_text;
using nlohmann::json;

class RunCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = gpf_test::fresh_test_dir("gpf-test-cli");
    fs::create_directories(dir_ / "work");
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  fs::path write_scene(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p;
  }

  Outcome gpf(const std::string& args) { return gpf_test::run_gpf(dir_ / "work", dir_, args); }

  fs::path dir_;
};

const char* kTinyScene = R"(name = "tiny"
[system]
particles = 100
width = 11
area_fraction = 0.3
[collisions]
e_n = 0.9
[run]
warmup = 20
sample = 40
)";

TEST_F(RunCommand, TinySceneWritesASaneSummary) {
  const fs::path scene = write_scene("tiny.toml", kTinyScene);
  const fs::path out = dir_ / "out";
  const Outcome o = gpf("run '" + scene.string() + "' --out '" + out.string() + "'");
  ASSERT_EQ(o.status, 0) << o.err;
  // 60 collisions per particle are far from steady: the one thing on stderr says so.
  EXPECT_EQ(o.err.rfind("gpf: warning: tiny: momentum_balance = ", 0), 0u) << o.err;
  EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err;
  EXPECT_NE(o.err.find("not a steady state"), std::string::npos) << o.err;
  EXPECT_NE(o.out.find("wrote " + (out / "summary.json").string()), std::string::npos) << o.out;
  ASSERT_TRUE(fs::exists(out / "summary.json"));
  // Written atomically: no temporary, checkpoint, partial or lock file is left next to them, only
  // the manifest that lists them.
  std::vector<std::string> files;
  for (const auto& f : fs::directory_iterator(out)) files.push_back(f.path().filename().string());
  std::sort(files.begin(), files.end());
  EXPECT_EQ(files, (std::vector<std::string>{"gpf-manifest.json", "run.h5", "summary.json"}));
  const json manifest = read_json(out / "gpf-manifest.json");
  EXPECT_EQ(manifest["state"], "finished");
  EXPECT_EQ(manifest["files"], json::array({"run.h5", "summary.json"}));

  const json s = read_json(out / "summary.json");
  for (const char* key : {"schema_version",
                          "name",
                          "version",
                          "seed",
                          "particles",
                          "length",
                          "width",
                          "area_fraction",
                          "collisions",
                          "collisions_per_particle",
                          "time",
                          "wall_seconds",
                          "collisions_per_second",
                          "temperature",
                          "pressure_Z",
                          "collision_rate",
                          "mean_tc_fraction",
                          "energy_drift",
                          "momentum_balance",
                          "units",
                          "scene"})
    EXPECT_TRUE(s.contains(key)) << key;
  // One name per quantity (summary.json schema version 2).
  EXPECT_EQ(s["schema_version"], 2);
  for (const char* gone :
       {"wall_momentum_ratio", "mean_velocity_x", "energy_balance_ratio", "tc_fraction"})
    EXPECT_FALSE(s.contains(gone)) << gone;
  EXPECT_EQ(s["units"]["momentum_balance"], "1");
  EXPECT_EQ(s["units"]["mean_flow_rate"], "d tau-1");
  EXPECT_EQ(s["units"]["sampling.time"], "tau");
  EXPECT_EQ(s["name"], "tiny");
  EXPECT_EQ(s["particles"], 100);
  EXPECT_EQ(s["seed"], 1);
  EXPECT_DOUBLE_EQ(s["width"].get<double>(), 11.0);
  EXPECT_DOUBLE_EQ(s["length"].get<double>(), std::numbers::pi * 100 / (4 * 0.3 * 11));
  EXPECT_GE(s["collisions_per_particle"].get<double>(), 60.0);
  // Stops at the first sample past the target: at most one sampling interval beyond it (3x the
  // mean collisions per interval, since the flow still speeds up after so short a warm-up).
  const double per_interval =
      s["sampling"]["sample_every"].get<double>() * s["collision_rate"].get<double>();
  EXPECT_LT(s["collisions_per_particle"].get<double>(), 60.0 + 3 * per_interval);
  EXPECT_GT(s["time"].get<double>(), 0.0);
  EXPECT_GT(s["collisions"].get<std::uint64_t>(), 100u * 60 / 2 - 1);
  EXPECT_GT(s["temperature"].get<double>(), 0.0);
  EXPECT_GT(s["pressure_Z"].get<double>(), 1.0);  // the collision virial is positive
  EXPECT_GT(s["collision_rate"].get<double>(), 0.0);
  const double tc = s["mean_tc_fraction"].get<double>();
  EXPECT_GE(tc, 0.0);
  EXPECT_LE(tc, 1.0);
  EXPECT_TRUE(s["energy_drift"].is_null());  // inelastic: drift means nothing
  ASSERT_TRUE(s["momentum_balance"].is_number());
  EXPECT_GT(s["momentum_balance"].get<double>(), 0.0);
  EXPECT_GT(s["sampling"]["samples"].get<int>(), 5);  // 40 per particle at ~2.5 per sample
  EXPECT_DOUBLE_EQ(s["scene"]["collisions"]["e_n"].get<double>(), 0.9);
  EXPECT_DOUBLE_EQ(s["scene"]["collisions"]["e_w"].get<double>(), 0.9);
  EXPECT_EQ(s["scene"]["system"]["boundary_y"], "walls");
  EXPECT_DOUBLE_EQ(s["scene"]["run"]["sample"].get<double>(), 40.0);
}

TEST_F(RunCommand, ElasticPeriodicBoxMatchesHardDiskTheory) {
  const fs::path scene = write_scene("box.toml", R"(name = "elastic-small"
[system]
particles = 400
width = 20
area_fraction = 0.3
boundary_y = "periodic"
gravity = 0
[collisions]
e_n = 1
[run]
warmup = 10
sample = 60
)");
  // Default output directory: renders/<name>/ under the working directory.
  const Outcome o = gpf("run '" + scene.string() + "' --quiet");
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_EQ(o.out, "");  // --quiet
  const fs::path summary = dir_ / "work/renders/elastic-small/summary.json";
  ASSERT_TRUE(fs::exists(summary));
  const json s = read_json(summary);

  ASSERT_TRUE(s["energy_drift"].is_number());
  EXPECT_LT(std::fabs(s["energy_drift"].get<double>()), 1e-10);
  EXPECT_TRUE(s["momentum_balance"].is_null());  // no gravity
  EXPECT_EQ(s["sampling"]["wall_collisions"], 0);
  EXPECT_DOUBLE_EQ(s["mean_tc_fraction"].get<double>(), 0.0);  // e = 1: the TC rule changes nothing
  // Elastic with zero total momentum: the temperature stays T0 = 1.
  EXPECT_NEAR(s["temperature"].get<double>(), 1.0, 1e-9);
  // Henderson's equation of state and the Enskog collision frequency at nu = 0.3.
  const double nu = 0.3;
  const double z_henderson = (1 + nu * nu / 8) / ((1 - nu) * (1 - nu));
  const double g0 = (1 - 7 * nu / 16) / ((1 - nu) * (1 - nu));
  const double enskog = 2 * std::sqrt(std::numbers::pi) * (4 * nu / std::numbers::pi) * g0;
  EXPECT_NEAR(s["pressure_Z"].get<double>(), z_henderson, 0.08 * z_henderson);
  EXPECT_NEAR(s["collision_rate"].get<double>(), enskog, 0.08 * enskog);
}

TEST_F(RunCommand, RenderWritesOneFramePerIntervalAtTheConfiguredSize) {
  const fs::path scene = write_scene("tiny.toml", kTinyScene);
  // An earlier run into the same folder with twice as many frames, and a file that is not a
  // frame; the new run replaces the earlier one (--force).
  ASSERT_EQ(gpf("run '" + scene.string() + "' --out out --quiet --set render.every=0.25 " +
                "--set render.width=32 --set render.height=32")
                .status,
            0);
  std::ofstream(dir_ / "work" / "out" / "frames" / "notes.txt") << "mine";
  const Outcome o =
      gpf("run '" + scene.string() + "' --out out --quiet --set render.every=0.5 --force " +
          "--set render.width=96 --set render.height=64 --set render.color_by=density");
  ASSERT_EQ(o.status, 0) << o.err;
  const json s = read_json(dir_ / "work" / "out" / "summary.json");
  // Frames at t = 0, 0.5, 1, ... up to the end of the run.
  const auto expected = static_cast<std::size_t>(std::floor(s["time"].get<double>() / 0.5)) + 1;
  ASSERT_GT(expected, 3u);
  EXPECT_EQ(s["files"]["rendered_frames"].get<std::size_t>(), expected);
  std::size_t count = 0;
  for (const auto& e : fs::directory_iterator(dir_ / "work" / "out" / "frames"))
    count += e.path().filename().string().starts_with("frame_");
  EXPECT_EQ(count, expected);  // the earlier run's frames are gone with it
  EXPECT_TRUE(fs::exists(dir_ / "work" / "out" / "frames" / "notes.txt"));
  for (std::size_t k : {std::size_t(0), expected - 1}) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06zu.png", k);
    const gpf::render::Image img = gpf::render::read_png(dir_ / "work" / "out" / "frames" / name);
    EXPECT_EQ(img.width, 96) << name;
    EXPECT_EQ(img.height, 64) << name;
  }
  EXPECT_FALSE(fs::exists(dir_ / "work" / "out" / "frames" /
                          ("frame_" + std::string(6 - std::to_string(expected).size(), '0') +
                           std::to_string(expected) + ".png")));
}

TEST_F(RunCommand, MovieHoldsEveryRenderedFrameAtTheConfiguredRate) {
  const fs::path scene = write_scene("tiny.toml", kTinyScene);
  // The movie of an earlier run into the same folder must not survive the run that replaces it
  // without one.
  const std::string movie =
      " --set render.every=0.5 --set render.width=97 --set "
      "render.height=64 --set movie.enabled=true --set movie.fps=5";
  ASSERT_EQ(gpf("run '" + scene.string() + "' --out out --quiet" + movie).status, 0);
  ASSERT_TRUE(fs::exists(dir_ / "work" / "out" / "movie.mp4"));
  ASSERT_EQ(gpf("run '" + scene.string() + "' --out out --quiet --force").status, 0);
  EXPECT_FALSE(fs::exists(dir_ / "work" / "out" / "movie.mp4"));

  const Outcome o = gpf("run '" + scene.string() + "' --out out --quiet --force" + movie);
  ASSERT_EQ(o.status, 0) << o.err;
  const json s = read_json(dir_ / "work" / "out" / "summary.json");
  EXPECT_EQ(s["files"]["movie"], "movie.mp4");
  EXPECT_EQ(s["scene"]["movie"]["fps"], 5);
  const MovieInfo m = probe_movie(dir_ / "work" / "out" / "movie.mp4");
  EXPECT_EQ(m.frames, s["files"]["rendered_frames"].get<long>());
  EXPECT_GT(m.frames, 3);
  EXPECT_EQ(m.width, 96);  // 97 rounded down to even for yuv420p
  EXPECT_EQ(m.height, 64);
  EXPECT_NEAR(m.fps, 5.0, 1e-9);
  EXPECT_NE(o.err.find("cropped to 96x64"), std::string::npos) << o.err;
  EXPECT_FALSE(fs::exists(dir_ / "work" / "out" / "movie.mp4.part"));
}

TEST_F(RunCommand, NoGlContextFailsBeforeTheRunNamingTheBackend) {
  const fs::path scene = write_scene("tiny.toml", kTinyScene);
  // glvnd with no vendor library: EGL cannot give a display, as on a machine without Mesa's EGL.
  const fs::path err = dir_ / "stderr.txt";
  const std::string cmd =
      "cd '" + (dir_ / "work").string() +
      "' && env -u CI __EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent.json '" GPF_BINARY "' run '" +
      scene.string() + "' --out out --quiet --set render.every=1 --set render.gl=egl 2>'" +
      err.string() + "'";
  const int rc = std::system(cmd.c_str());
  const int status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  if (status == 0) GTEST_SKIP() << "this EGL does not go through glvnd: cannot make it fail";
  EXPECT_EQ(status, 1);
  const std::string message = read_text(err);
  EXPECT_NE(message.find("gpf: error: "), std::string::npos) << message;
  EXPECT_NE(message.find("render.gl = \"egl\""), std::string::npos) << message;
  EXPECT_NE(message.find("egl: "), std::string::npos) << message;
  EXPECT_EQ(std::count(message.begin(), message.end(), '\n'), 1) << message;
  EXPECT_FALSE(fs::exists(dir_ / "work" / "out" / "summary.json"));
  EXPECT_FALSE(fs::exists(dir_ / "work" / "out" / "frames"));
}

TEST_F(RunCommand, OverridesReachTheRunAndMayPrecedeTheScene) {
  const fs::path scene = write_scene("tiny.toml", kTinyScene);
  const Outcome o = gpf("run --set collisions.e_n=0.95 '" + scene.string() +
                        "' --set system.boundary_y=periodic --out out --quiet");
  ASSERT_EQ(o.status, 0) << o.err;
  const json s = read_json(dir_ / "work/out/summary.json");
  EXPECT_DOUBLE_EQ(s["scene"]["collisions"]["e_n"].get<double>(), 0.95);
  EXPECT_DOUBLE_EQ(s["scene"]["collisions"]["e_w"].get<double>(), 0.95);
  EXPECT_EQ(s["scene"]["system"]["boundary_y"], "periodic");
  EXPECT_EQ(s["sampling"]["wall_collisions"], 0);  // no walls left
  EXPECT_EQ(s["scene"]["overrides"],
            json::array({"collisions.e_n=0.95", "system.boundary_y=periodic"}));
}

TEST_F(RunCommand, BadSceneFailsWithOneLineAndWritesNothing) {
  const fs::path scene = write_scene("bad.toml", "name = \"bad\"\n[collisions]\ne_n = 1.5\n");
  const fs::path out = dir_ / "out";
  Outcome o = gpf("run '" + scene.string() + "' --out '" + out.string() + "'");
  EXPECT_EQ(o.status, 2);
  EXPECT_EQ(o.err, "gpf: error: " + scene.string() +
                       ": collisions.e_n = 1.5 is out of range; allowed: 0 < e_n <= 1\n");
  EXPECT_EQ(o.out, "");
  EXPECT_FALSE(fs::exists(out));
  // Nor the default output directory.
  o = gpf("run '" + scene.string() + "'");
  EXPECT_EQ(o.status, 2);
  EXPECT_FALSE(fs::exists(dir_ / "work/renders"));
}

TEST_F(RunCommand, UnknownOverrideKeyIsNamed) {
  const fs::path scene = write_scene("tiny.toml", kTinyScene);
  const Outcome o = gpf("run '" + scene.string() + "' --set collisions.e_nn=0.5");
  EXPECT_EQ(o.status, 2);
  EXPECT_EQ(o.err.rfind("gpf: error: ", 0), 0u) << o.err;
  EXPECT_NE(o.err.find("--set collisions.e_nn=0.5"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("did you mean collisions.e_n?"), std::string::npos) << o.err;
  EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1);
  EXPECT_FALSE(fs::exists(dir_ / "work/renders"));
}

TEST_F(RunCommand, MissingSceneFileIsNamed) {
  const Outcome o = gpf("run '" + (dir_ / "nope.toml").string() + "'");
  EXPECT_EQ(o.status, 2);
  EXPECT_EQ(o.err, "gpf: error: " + (dir_ / "nope.toml").string() + ": scene file not found\n");
}

TEST_F(RunCommand, UnusableOutputDirectoryFails) {
  const fs::path scene = write_scene("tiny.toml", kTinyScene);
  std::ofstream(dir_ / "a-file") << "x";
  const Outcome o =
      gpf("run '" + scene.string() + "' --out '" + (dir_ / "a-file/sub").string() + "'");
  EXPECT_EQ(o.status, 1);
  EXPECT_NE(o.err.find("gpf: error: cannot create the output directory"), std::string::npos)
      << o.err;
}

// Usage errors: one line with the one prefix, exit status 2; an unknown command is named with the
// nearest known one.
TEST_F(RunCommand, UnknownCommandsAreNamedWithTheNearest) {
  const Outcome runn = gpf("runn scene.toml");
  EXPECT_EQ(runn.status, 2);
  EXPECT_EQ(runn.err, "gpf: error: unknown command 'runn'; did you mean 'run'?; see gpf --help\n");
  const Outcome plto = gpf("plto run.h5");
  EXPECT_EQ(plto.status, 2);
  EXPECT_NE(plto.err.find("did you mean 'plot'?"), std::string::npos) << plto.err;
  const Outcome far = gpf("frobnicate");
  EXPECT_EQ(far.status, 2);
  EXPECT_NE(far.err.find("unknown command 'frobnicate'; commands: run, render, sweep"),
            std::string::npos)
      << far.err;
  const Outcome none = gpf("");
  EXPECT_EQ(none.status, 2);
  EXPECT_EQ(none.err.rfind("gpf: error: a command is needed: run, render", 0), 0u) << none.err;
  for (const char* args : {"run --frobnicate", "plot", "bench --only zz", "export x --format pdb",
                           "waves x --blocks 1"}) {
    const Outcome o = gpf(args);
    EXPECT_EQ(o.status, 2) << args << "\n" << o.err;
    EXPECT_EQ(o.err.rfind("gpf: error: ", 0), 0u) << args << "\n" << o.err;
    EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << args << "\n" << o.err;
  }
}

TEST_F(RunCommand, HelpListsRunAndBench) {
  const Outcome o = gpf("--help");
  EXPECT_EQ(o.status, 0);
  const auto subcommands = o.out.find("Subcommands:");
  ASSERT_NE(subcommands, std::string::npos) << o.out;
  EXPECT_NE(o.out.find("\n  run ", subcommands), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("\n  bench ", subcommands), std::string::npos) << o.out;

  const Outcome run_help = gpf("run --help");
  EXPECT_EQ(run_help.status, 0);
  for (const char* option : {"--out", "--set", "--quiet", "scene"})
    EXPECT_NE(run_help.out.find(option), std::string::npos) << option << "\n" << run_help.out;
}

TEST_F(RunCommand, BenchRepeatPrintsTheFastestWithItsSpread) {
  // The dilute case is the quickest to set up; 0.05 s per measurement. Nothing about speed is
  // asserted, only that the row is there and the spread (slowest / fastest) is >= 1.
  const Outcome o = gpf("bench --only d --seconds 0.05 --repeat 2");
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_NE(o.out.find("best of 2"), std::string::npos) << o.out;
  const auto row = o.out.find("\nd ");
  ASSERT_NE(row, std::string::npos) << o.out;
  const std::string line = o.out.substr(row + 1, o.out.find('\n', row + 1) - row - 1);
  const double spread = std::stod(line.substr(line.find_last_of(' ') + 1));
  EXPECT_GE(spread, 1.0) << line;
  EXPECT_LT(spread, 100.0) << line;
  EXPECT_EQ(gpf("bench --only d --repeat 0").status, 2);
}

TEST_F(RunCommand, BenchMemoryProbeFindsLoadsInFlightFasterThanOneAtATime) {
  // About 1.5 s (256 MB set up). Nothing about speed is asserted beyond what every out-of-order
  // core of the last fifteen years does: it keeps ten or more cache misses in flight, so 32
  // independent chases through memory deliver lines more than 4 times faster than one chase,
  // whose every load waits for the last (here 10 against 220-320 ns). A probe whose chases depended
  // on each other would give about the same figure twice.
  const Outcome o = gpf("bench --only memory");
  ASSERT_EQ(o.status, 0) << o.err;
  const auto at = o.out.find("main memory (random 64-byte lines in 256 MB): ");
  ASSERT_EQ(at, 0u) << o.out;  // the probe alone: no case table before it
  double latency = 0, line = 0;
  ASSERT_EQ(std::sscanf(o.out.c_str() + o.out.find(':') + 1,
                        " %lf ns per dependent load, %lf ns per line", &latency, &line),
            2)
      << o.out;
  EXPECT_GT(line, 0.0) << o.out;
  EXPECT_LT(line, latency / 4) << o.out;
}

TEST_F(RunCommand, BenchScalingVerdictFollowsItsRows) {
  // About 3 s (a million disks set up). Nothing about speed is asserted: the last line's ratio
  // and verdict must be those of the rows above it.
  const Outcome o = gpf("bench --only scaling --seconds 0.02");
  ASSERT_EQ(o.status, 0) << o.err;
  std::istringstream in(o.out.substr(o.out.find("ns/coll/log2N")));
  std::string line;
  std::getline(in, line);
  std::vector<double> ns;
  for (int k = 0; k < 4 && std::getline(in, line); ++k) {
    std::istringstream row(line);
    double n = 0, rate = 0, cost = 0;
    row >> n >> rate >> cost;
    ns.push_back(cost);
  }
  ASSERT_EQ(ns.size(), 4u) << o.out;
  std::getline(in, line);
  ASSERT_EQ(line.rfind("from N = 1000 to 1000000: cost per collision x", 0), 0u) << o.out;
  const double ratio = std::stod(line.substr(line.find('x') + 1));
  // The rows print whole nanoseconds (>= ~100 here): the ratio of the printed values is within
  // 0.02 of the unrounded one at the ratios seen (2-4).
  EXPECT_NEAR(ratio, ns[3] / ns[0], 0.02) << o.out;
  EXPECT_NE(line.find("log N x2.00"), std::string::npos) << line;  // log 1e6 / log 1e3
  // The verdict compares the unrounded ratio: checked where rounding cannot decide it.
  const bool within = line.find("within log N") != std::string::npos;
  if (std::abs(ratio - 2.0) > 0.01) {
    EXPECT_EQ(within, ratio < 2.0) << line;
  }
}

// A result names the binary that made it: summary.json, run.h5 and --version agree on the commit,
// and it is the source tree's own: the last commit that changed the binary's inputs, with -dirty
// when they have uncommitted changes.
TEST_F(RunCommand, OutputsNameTheCommitOfTheBinary) {
  const fs::path out = dir_ / "out";
  const Outcome o = gpf("run '" + write_scene("tiny.toml", kTinyScene).string() +
                        "' --quiet --out '" + out.string() + "'");
  ASSERT_EQ(o.status, 0) << o.err;
  const std::string commit = read_json(out / "summary.json")["commit"].get<std::string>();
  const auto parameters = gpf::H5mdReader(out / "run.h5").parameters();
  ASSERT_TRUE(parameters.has_value());
  EXPECT_EQ(parameters->commit, commit);
  EXPECT_NE(gpf("--version").out.find("(commit " + commit + ")"), std::string::npos);
  FILE* git =
      ::popen("git -C '" GPF_SOURCE_DIR
              "' log -1 --format=%H -- src shaders CMakeLists.txt cmake 2>/dev/null | cut -c1-12",
              "r");
  char head[64] = {};
  const bool got = git && std::fgets(head, sizeof head, git);
  const bool in_git = git && ::pclose(git) == 0 && got;
  if (!in_git) {
    EXPECT_EQ(commit, "unknown");
    return;
  }
  std::string expected(head);
  expected.erase(expected.find_last_not_of("\n") + 1);
  EXPECT_TRUE(commit == expected || commit == expected + "-dirty") << commit << " vs " << expected;
}

TEST_F(RunCommand, VersionAndUsageErrors) {
  const Outcome v = gpf("--version");
  EXPECT_EQ(v.status, 0);
  EXPECT_EQ(v.out.rfind("gpf ", 0), 0u) << v.out;
  const Outcome none = gpf("");
  EXPECT_EQ(none.status, 2);
  EXPECT_EQ(none.err.rfind("gpf: error: ", 0), 0u) << none.err;
  const Outcome bad_flag = gpf("run x.toml --frobnicate");
  EXPECT_EQ(bad_flag.status, 2);
  EXPECT_NE(bad_flag.err.find("--frobnicate"), std::string::npos) << bad_flag.err;
}

}  // namespace
