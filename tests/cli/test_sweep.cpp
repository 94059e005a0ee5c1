// gpf sweep end to end: the built binary on tiny sweeps in a temporary directory.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "h5md/h5md_reader.hpp"
#include "scene/scene.hpp"

#include "cli_test_support.hpp"

namespace {

namespace fs = std::filesystem;
using gpf_test::Outcome;
using gpf_test::read_json;
using gpf_test::read_text;
using gpf_test::same_bits;
using nlohmann::json;

// Two swept keys of two values each; the runs take milliseconds.
const char* kBase = R"(name = "tiny"
[system]
particles = 60
width = 9
area_fraction = 0.3
[collisions]
e_n = 0.9
[run]
warmup = 50
sample = 300
[stats]
bins = 4
pair_range = 3
)";
const char* kSweep2x2 = R"([sweep]
"system.area_fraction" = [0.2, 0.3]
"collisions.e_n" = [0.95, 0.9]
)";
const std::vector<std::string> kFolders2x2 = {
    "area_fraction=0.2,e_n=0.95", "area_fraction=0.2,e_n=0.9", "area_fraction=0.3,e_n=0.95",
    "area_fraction=0.3,e_n=0.9"};

class Sweep : public gpf_test::ScratchTest {
 protected:
  Sweep() : ScratchTest("gpf-test-sweep") {}
};

// Every observable of two run.h5 files bit for bit.
void expect_identical_results(const fs::path& a, const fs::path& b) {
  const gpf::H5mdReader ra(a), rb(b);
  ASSERT_EQ(ra.observables(), rb.observables());
  ASSERT_FALSE(ra.observables().empty());
  for (const auto& path : ra.observables())
    EXPECT_TRUE(same_bits(ra.read(path).values, rb.read(path).values)) << a << ": " << path;
}

// The summary's numbers without those that measure the machine rather than the flow.
json physics_of(json summary) {
  for (const char* k : {"wall_seconds", "collisions_per_second"}) summary.erase(k);
  summary["scene"].erase("file");
  return summary;
}

}  // namespace

TEST_F(Sweep, RunsEveryPointThenSkipsThemWhenRunAgain) {
  write_scene("s.toml", std::string(kBase) + kSweep2x2);
  const Outcome first = gpf("sweep s.toml -j 2 --out out");
  ASSERT_EQ(first.status, 0) << first.err;
  const json index = read_json(dir_ / "out" / "index.json");
  ASSERT_EQ(index["points"].size(), 4u);
  EXPECT_EQ(index["keys"], json({"system.area_fraction", "collisions.e_n"}));
  for (std::size_t k = 0; k < 4; ++k) {
    const json& p = index["points"][k];
    // File order, first key slowest, as documented; the folder names the values as written.
    EXPECT_EQ(p["folder"], kFolders2x2[k]);
    EXPECT_EQ(p["name"], "tiny/" + kFolders2x2[k]);
    EXPECT_EQ(p["status"], "finished");
    EXPECT_EQ(p["action"], "started");
    EXPECT_GT(p["collisions_per_second"].get<double>(), 0);
    EXPECT_TRUE(p["momentum_balance"].is_number());
    const fs::path folder = dir_ / "out" / kFolders2x2[k];
    ASSERT_TRUE(fs::exists(folder / "run.h5"));
    EXPECT_FALSE(fs::exists(folder / "checkpoint.gpf"));
    // Each folder really holds its own point.
    const json s = read_json(folder / "summary.json");
    EXPECT_EQ(s["scene"]["system"]["area_fraction"], p["parameters"]["system.area_fraction"]);
    EXPECT_EQ(s["scene"]["collisions"]["e_n"], p["parameters"]["collisions.e_n"]);
    EXPECT_EQ(s["scene"]["collisions"]["e_w"], p["parameters"]["collisions.e_n"]);
  }
  EXPECT_EQ(index["points"][1]["parameters"]["collisions.e_n"], 0.9);
  EXPECT_NE(first.out.find("[4/4]"), std::string::npos) << first.out;

  const auto stamp = fs::last_write_time(dir_ / "out" / kFolders2x2[0] / "run.h5");
  const std::string summary = read_text(dir_ / "out" / kFolders2x2[0] / "summary.json");
  const Outcome again = gpf("sweep s.toml --out out");
  ASSERT_EQ(again.status, 0) << again.err;
  const json index2 = read_json(dir_ / "out" / "index.json");
  for (const json& p : index2["points"]) {
    EXPECT_EQ(p["status"], "finished");
    EXPECT_EQ(p["action"], "skipped");
  }
  EXPECT_EQ(fs::last_write_time(dir_ / "out" / kFolders2x2[0] / "run.h5"), stamp);
  EXPECT_EQ(read_text(dir_ / "out" / kFolders2x2[0] / "summary.json"), summary);
  // The kept values come from the stored summaries.
  EXPECT_EQ(index2["points"][2]["momentum_balance"], index["points"][2]["momentum_balance"]);
  EXPECT_NE(again.out.find("skipped"), std::string::npos);
}

TEST_F(Sweep, ParallelPointsGiveTheSameResultsAsOneAtATime) {
  write_scene("s.toml", std::string(kBase) + kSweep2x2);
  ASSERT_EQ(gpf("sweep s.toml -j 1 --out one --quiet").status, 0);
  ASSERT_EQ(gpf("sweep s.toml -j 2 --out two --quiet").status, 0);
  for (const auto& f : kFolders2x2) {
    expect_identical_results(dir_ / "one" / f / "run.h5", dir_ / "two" / f / "run.h5");
    EXPECT_EQ(physics_of(read_json(dir_ / "one" / f / "summary.json")),
              physics_of(read_json(dir_ / "two" / f / "summary.json")))
        << f;
  }
  // ... and different points differ (the comparison above is not vacuous).
  EXPECT_NE(physics_of(read_json(dir_ / "one" / kFolders2x2[0] / "summary.json"))["temperature"],
            physics_of(read_json(dir_ / "one" / kFolders2x2[1] / "summary.json"))["temperature"]);
}

TEST_F(Sweep, KilledPointIsResumedAndEndsAsIfNeverKilled) {
  // One point, long enough (about a second) to be killed after its first checkpoint.
  const std::string scene = R"(name = "long"
[system]
particles = 400
width = 15
area_fraction = 0.4
[collisions]
e_n = 0.9
[run]
warmup = 300
sample = 3000
[stats]
pair_range = 5
[output]
checkpoint_every = 0.02
[sweep]
"collisions.beta_w" = [0.6]
)";
  write_scene("long.toml", scene);
  const fs::path point = dir_ / "out" / "beta_w=0.6";
  // The run the sweep itself would start, killed once it has checkpointed.
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::chdir(dir_.c_str());
    std::freopen("/dev/null", "w", stdout);
    ::execl(GPF_BINARY, GPF_BINARY, "run", "long.toml", "--out", point.c_str(), "--quiet", "--set",
            "collisions.beta_w=0.6", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!fs::exists(point / "checkpoint.gpf") && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run ended before it could be killed";
  ASSERT_TRUE(fs::exists(point / "checkpoint.gpf"));
  ASSERT_FALSE(fs::exists(point / "run.h5"));

  const Outcome o = gpf("sweep long.toml --out out");
  ASSERT_EQ(o.status, 0) << o.err;
  const json p = read_json(dir_ / "out" / "index.json")["points"][0];
  EXPECT_EQ(p["action"], "resumed");
  EXPECT_EQ(p["status"], "finished");
  EXPECT_FALSE(fs::exists(point / "checkpoint.gpf"));
  ASSERT_EQ(gpf("sweep long.toml --out whole --quiet").status, 0);
  expect_identical_results(point / "run.h5", dir_ / "whole" / "beta_w=0.6" / "run.h5");
}

TEST_F(Sweep, BadSweepEntriesAreOneClearErrorAndNothingRuns) {
  struct Case {
    std::string entry;
    std::vector<std::string> expected;
  };
  const std::vector<Case> cases = {
      {R"("system.area_fractoin" = [0.1])",
       {R"(sweep."system.area_fractoin")", "unknown key system.area_fractoin",
        "did you mean system.area_fraction?"}},
      {R"("e_n" = [0.9])", {R"(sweep."e_n")", "did you mean collisions.e_n?"}},
      {R"("system.area_fraction" = [])",
       {R"(sweep."system.area_fraction" = [] is empty)", "1e-06 <= area_fraction < 0.9069"}},
      {R"("system.area_fraction" = 0.1)",
       {R"(sweep."system.area_fraction" = 0.1 is a floating-point number, not a list)"}},
      {R"("system.area_fraction" = [0.1, 2])",
       {R"(sweep."system.area_fraction" = 2 is out of range)",
        "allowed: 1e-06 <= area_fraction < 0.9069"}},
      {R"("system.area_fraction" = [0.1, "dense"])",
       {R"(sweep."system.area_fraction" = "dense" has the wrong type (a string))"}},
      {R"("system.particles" = [60, 1.5])",
       {R"(sweep."system.particles" = 1.5 has the wrong type)", "an integer"}},
      {R"("collisions.e_n" = [0.9, 0.90])", {R"(sweep."collisions.e_n")", "twice"}},
      {R"("name" = ["a", "b"])", {R"(sweep."name")", "cannot be swept"}},
      // Valid alone, impossible together with the base scene: the point is named.
      {"\"system.area_fraction\" = [0.3, 0.89]\n\"collisions.e_n\" = [0.9]",
       {R"(sweep."system.area_fraction" = 0.89 packs the disks too densely)",
        "at the sweep point area_fraction=0.89,e_n=0.9"}},
  };
  for (const Case& c : cases) {
    write_scene("bad.toml", std::string(kBase) + "[sweep]\n" + c.entry + "\n");
    const Outcome o = gpf("sweep bad.toml --out out");
    EXPECT_EQ(o.status, 2) << c.entry;
    EXPECT_EQ(o.err.rfind("gpf: error: bad.toml: ", 0), 0u) << o.err;
    EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err;
    for (const auto& e : c.expected) EXPECT_NE(o.err.find(e), std::string::npos) << o.err;
    EXPECT_FALSE(fs::exists(dir_ / "out")) << c.entry;  // validated before anything runs
  }
  // --set of a swept key would silently drop the list.
  write_scene("s.toml", std::string(kBase) + kSweep2x2);
  const Outcome o = gpf("sweep s.toml --out out --set system.area_fraction=0.1");
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find(R"(sweep."system.area_fraction": is swept)"), std::string::npos) << o.err;
  // gpf run does not silently run the base scene of a sweep file...
  const Outcome run = gpf("run s.toml --out r --quiet");
  EXPECT_EQ(run.status, 2);
  EXPECT_NE(run.err.find("is a sweep"), std::string::npos) << run.err;
  EXPECT_FALSE(fs::exists(dir_ / "r"));
  // ... but runs one point when every swept key is given.
  EXPECT_EQ(gpf("run s.toml --out r --quiet --set system.area_fraction=0.2 --set "
                "collisions.e_n=0.9")
                .status,
            0);
}

TEST_F(Sweep, FolderWithAnotherScenesResultsIsRefused) {
  write_scene("s.toml", std::string(kBase) + kSweep2x2);
  ASSERT_EQ(gpf("sweep s.toml --out out --quiet").status, 0);
  const fs::path victim = dir_ / "out" / kFolders2x2[3] / "summary.json";
  const std::string before = read_text(victim);
  // Same sweep, another base scene: every stored point is of a different scene.
  std::string other = std::string(kBase) + kSweep2x2;
  other.replace(other.find("particles = 60"), 14, "particles = 61");
  write_scene("s.toml", other);
  const Outcome o = gpf("sweep s.toml --out out");
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("holds the results of a different scene"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("system.particles = 61 in this sweep, 60 in the stored run"),
            std::string::npos)
      << o.err;
  EXPECT_EQ(read_text(victim), before);
  // A change that only a swept key's base value sees is no change at all: still skipped.
  std::string same = std::string(kBase) + kSweep2x2;
  same.replace(same.find("e_n = 0.9"), 9, "e_n = 0.5");
  write_scene("s.toml", same);
  const Outcome again = gpf("sweep s.toml --out out");
  EXPECT_EQ(again.status, 0) << again.err;
  const json written_index = read_json(dir_ / "out" / "index.json");
  for (const json& p : written_index["points"]) EXPECT_EQ(p["action"], "skipped");
}

TEST_F(Sweep, AFailingPointIsReportedAndTheOthersFinish) {
  write_scene("s.toml", std::string(kBase) + kSweep2x2);
  fs::create_directories(dir_ / "out");
  // A file where the second point's folder should be: that point cannot even start.
  std::ofstream(dir_ / "out" / kFolders2x2[1]) << "in the way";
  const Outcome o = gpf("sweep s.toml --out out -j 2");
  EXPECT_EQ(o.status, 1);
  EXPECT_NE(o.err.find("tiny/" + kFolders2x2[1] + ": failed"), std::string::npos) << o.err;
  const json index = read_json(dir_ / "out" / "index.json");
  for (std::size_t k = 0; k < 4; ++k)
    EXPECT_EQ(index["points"][k]["status"], k == 1 ? "failed" : "finished") << k;
  EXPECT_TRUE(index["points"][1]["error"].is_string());
}

TEST_F(Sweep, APlainSceneIsASweepOfOnePointInTheOutputDirectory) {
  write_scene("plain.toml", kBase);
  const Outcome o = gpf("sweep plain.toml");
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_TRUE(fs::exists(dir_ / "renders" / "tiny" / "run.h5"));  // where gpf run puts it
  const json index = read_json(dir_ / "renders" / "tiny" / "index.json");
  ASSERT_EQ(index["points"].size(), 1u);
  EXPECT_EQ(index["points"][0]["folder"], ".");
  EXPECT_EQ(index["points"][0]["name"], "tiny");
  EXPECT_TRUE(index["points"][0]["parameters"].empty());
  EXPECT_EQ(index["points"][0]["status"], "finished");
}

// The paper's scenes: its parameters, and the values of each figure in the documented order,
// each point as 4 replicas (seeds 1-4) of 1e5 collisions per particle of sampling.
TEST(PaperScenes, HoldThePapersParametersAndPoints) {
  struct Expected {
    const char* file;
    std::string key;
    std::vector<double> values;
    double nu, e_n, beta_w;  // at the first point
  };
  const std::vector<double> densities = {0.015, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.56};
  const std::vector<Expected> all = {
      {"fig1-smooth.toml", "system.area_fraction", densities, 0.015, 0.99, 0.9},
      {"fig2-3-dissipation.toml", "collisions.e_n", {0.99, 0.95, 0.9, 0.85, 0.8}, 0.56, 0.99, 0.9},
      {"fig4-rough.toml", "system.area_fraction", densities, 0.015, 0.99, 0.1},
      {"fig4-roughness.toml", "collisions.beta_w", {0.1, 0.3, 0.5, 0.7, 0.9}, 0.015, 0.99, 0.1},
  };
  for (const Expected& x : all) {
    const gpf::Sweep sweep = gpf::load_sweep(fs::path(GPF_SOURCE_DIR) / "scenes" / x.file);
    ASSERT_EQ(sweep.keys, std::vector<std::string>{x.key}) << x.file;
    constexpr std::size_t kReplicas = 4;
    ASSERT_EQ(sweep.points.size(), kReplicas * x.values.size()) << x.file;
    for (std::size_t k = 0; k < sweep.points.size(); ++k) {
      EXPECT_EQ(std::get<double>(sweep.points[k].parameters[0].second.value),
                x.values[k / kReplicas]);
      const gpf::Scene& s = sweep.points[k].scene;
      EXPECT_EQ(s.engine.seed, 1 + k % kReplicas) << x.file;
      EXPECT_EQ(s.engine.particles, 900) << x.file;
      EXPECT_EQ(s.engine.width, 31.0) << x.file;
      EXPECT_EQ(s.stats.bins, 18) << x.file;
      EXPECT_EQ(s.run.sample, 1e5) << x.file;
      EXPECT_TRUE(s.run.warmup_auto) << x.file;
      EXPECT_EQ(s.engine.e_w, s.engine.e_n) << x.file;
    }
    const gpf::Scene& first = sweep.points[0].scene;
    EXPECT_EQ(first.area_fraction, x.nu) << x.file;
    EXPECT_EQ(first.engine.e_n, x.e_n) << x.file;
    EXPECT_EQ(first.engine.beta_w, x.beta_w) << x.file;
  }
}
