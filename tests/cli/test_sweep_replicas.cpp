// gpf sweep with run.replicas: every point as R seeds in <point>/seed=<s>, each an ordinary
// point, and their combination into <point>/combined.h5 and combined.json.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "h5md/h5md_reader.hpp"

#include "cli_test_support.hpp"

namespace {

namespace fs = std::filesystem;
using gpf_test::Outcome;
using gpf_test::read_json;
using gpf_test::read_text;
using nlohmann::json;

// Runs of milliseconds, as in test_sweep.cpp.
const char* kBase = R"(name = "tiny"
[system]
particles = 60
width = 9
area_fraction = 0.3
seed = 7
[collisions]
e_n = 0.9
[run]
warmup = 50
sample = 300
replicas = 3
[stats]
bins = 4
pair_range = 3
)";
const char* kSweep = R"([sweep]
"collisions.e_n" = [0.95, 0.9]
)";

class SweepReplicas : public gpf_test::ScratchTest {
 protected:
  SweepReplicas() : ScratchTest("gpf-test-replicas") {}
};

}  // namespace

TEST_F(SweepReplicas, EveryPointRunsAsThreeSeedsAndIsCombinedIntoTheirMeanAndError) {
  write_scene("s.toml", std::string(kBase) + kSweep);
  const Outcome o = gpf("sweep s.toml -j 2 --out out");
  ASSERT_EQ(o.status, 0) << o.err;
  const json index = read_json(dir_ / "out" / "index.json");
  ASSERT_EQ(index["points"].size(), 6u);
  EXPECT_EQ(index["replicas"], 3);
  ASSERT_EQ(index["replica_groups"].size(), 2u);
  const json& group = index["replica_groups"][1];
  EXPECT_EQ(group["folder"], "e_n=0.9");
  EXPECT_EQ(group["state"], "combined");
  EXPECT_EQ(group["seeds"], json({7, 8, 9}));
  EXPECT_EQ(group["combined"]["h5"], "e_n=0.9/combined.h5");
  EXPECT_EQ(index["points"][4]["folder"], "e_n=0.9/seed=8");
  EXPECT_EQ(index["points"][4]["replica_of"], "e_n=0.9");

  const fs::path point = dir_ / "out" / "e_n=0.9";
  std::vector<gpf::H5mdReader> runs;
  for (int seed : {7, 8, 9}) {
    const fs::path folder = point / ("seed=" + std::to_string(seed));
    ASSERT_TRUE(fs::exists(folder / "run.h5")) << folder;
    const json s = read_json(folder / "summary.json");
    EXPECT_EQ(s["seed"], seed);
    EXPECT_EQ(s["scene"]["system"]["seed"], seed);
    EXPECT_EQ(s["scene"]["collisions"]["e_n"], 0.9);
    runs.emplace_back(folder / "run.h5");
  }
  const gpf::H5mdReader combined(point / "combined.h5");
  // Three seeds are three different runs.
  const std::vector<double> ux0 = runs[0].read("profiles/Ux").values;
  EXPECT_NE(ux0, runs[1].read("profiles/Ux").values);
  EXPECT_NE(ux0, runs[2].read("profiles/Ux").values);
  // The mean and sd / sqrt(3) recomputed here from the three run.h5 files: equal to rounding
  // (the sums are taken in the same order, but nothing asks for the same bits).
  for (const std::string name : {"profiles/Ux", "profiles/T", "pressure_Z", "vdf/ux"}) {
    const std::size_t n = runs[0].read(name).values.size();
    const std::vector<double> mean = combined.read(name).values,
                              err = combined.read(name + "_err").values;
    ASSERT_EQ(mean.size(), n) << name;
    for (std::size_t i = 0; i < n; ++i) {
      double m = 0, ss = 0;
      for (const auto& r : runs) m += r.read(name).values[i] / 3;
      for (const auto& r : runs) ss += std::pow(r.read(name).values[i] - m, 2);
      if (!std::isfinite(m)) {
        EXPECT_TRUE(std::isnan(mean[i])) << name << "[" << i << "]";
        continue;
      }
      EXPECT_NEAR(mean[i], m, 1e-12 * (1 + std::abs(m))) << name << "[" << i << "]";
      EXPECT_NEAR(err[i], std::sqrt(ss / 2 / 3), 1e-12 * (1 + std::abs(m))) << name;
    }
  }
  // The mean single-run error of a dataset with errors, and the chi-square beside it.
  const std::vector<double> single = combined.read("profiles/Ux_err_single").values;
  for (std::size_t i = 0; i < single.size(); ++i) {
    double e = 0;
    for (const auto& r : runs) e += r.read("profiles/Ux_err").values[i] / 3;
    EXPECT_NEAR(single[i], e, 1e-12 * e);
  }
  const double chi2 = combined.read("profiles/Ux_replica_chi2").values.at(0);
  EXPECT_TRUE(std::isfinite(chi2) && chi2 > 0) << chi2;
  const auto attributes = combined.read_attributes("replicas");
  EXPECT_EQ(std::get<std::int64_t>(attributes.at("count")), 3);
  EXPECT_EQ(std::get<std::string>(attributes.at("seeds")), "7 8 9");
  EXPECT_EQ(std::get<std::string>(attributes.at("folders")), "seed=7 seed=8 seed=9");

  const json c = read_json(point / "combined.json");
  EXPECT_EQ(c["replicas"], 3);
  EXPECT_EQ(c["seeds"], json({7, 8, 9}));
  double pz = 0;
  for (int seed : {7, 8, 9})
    pz += read_json(point / ("seed=" + std::to_string(seed)) / "summary.json")["pressure_Z"]
              .get<double>() /
          3;
  EXPECT_NEAR(c["pressure_Z"]["mean"].get<double>(), pz, 1e-12 * pz);
  EXPECT_TRUE(c["pressure_Z"]["err"].is_number());
  EXPECT_TRUE(c["pressure_Z"]["err_single"].is_number());

  // gpf figures draws the combined points.
  const Outcome f = gpf("figures out --quiet");
  ASSERT_EQ(f.status, 0) << f.err;
  const json figures = read_json(dir_ / "out" / "figures" / "figures.json");
  EXPECT_EQ(figures["points_used"].size(), 2u) << figures.dump();
  // A point with an unsteady replica says so in the legends, as a single unsteady run does.
  bool unsteady = false;
  const json replica_index = read_json(dir_ / "out" / "index.json");
  for (const json& r : replica_index["points"])
    unsteady |= r.value("balances_steady", true) == false;
  const std::string csv = gpf_test::read_text(dir_ / "out" / "figures" / "fig3a-Ux.csv");
  EXPECT_EQ(csv.find("(not steady)") != std::string::npos, unsteady) << csv.substr(0, 600);

  // Run again: every replica is skipped, the combined files are kept.
  const auto stamp = fs::last_write_time(point / "combined.h5");
  const Outcome again = gpf("sweep s.toml --out out");
  ASSERT_EQ(again.status, 0) << again.err;
  const json rerun_index = read_json(dir_ / "out" / "index.json");
  for (const json& p : rerun_index["points"]) EXPECT_EQ(p["action"], "skipped");
  EXPECT_EQ(fs::last_write_time(point / "combined.h5"), stamp);
}

TEST_F(SweepReplicas, ListAndPointSeeTheReplicasAndTheLastOneCombines) {
  write_scene("s.toml", kBase);
  const Outcome list = gpf("sweep s.toml --list");
  ASSERT_EQ(list.status, 0) << list.err;
  EXPECT_EQ(list.out, "0\tseed=7\n1\tseed=8\n2\tseed=9\n");
  for (int i : {2, 0})
    ASSERT_EQ(gpf("sweep s.toml --out out --point " + std::to_string(i)).status, 0);
  EXPECT_FALSE(fs::exists(dir_ / "out" / "combined.h5"));
  const Outcome last = gpf("sweep s.toml --out out --point 1");
  ASSERT_EQ(last.status, 0) << last.err;
  EXPECT_TRUE(fs::exists(dir_ / "out" / "seed=8" / "run.h5"));
  EXPECT_TRUE(fs::exists(dir_ / "out" / "combined.h5")) << last.out;
  EXPECT_TRUE(fs::exists(dir_ / "out" / "combined.json"));
  const Outcome status = gpf("sweep s.toml --out out --status");
  EXPECT_EQ(status.status, 0) << status.out << status.err;
  EXPECT_EQ(status.out.find("not combined"), std::string::npos) << status.out;
  EXPECT_FALSE(fs::exists(dir_ / "out" / "index.json"));  // --status only looks
  // Combined files that went missing: --status names the group and what combines it, and
  // combines nothing itself.
  fs::remove(dir_ / "out" / "combined.json");
  const Outcome missing = gpf("sweep s.toml --out out --status");
  EXPECT_EQ(missing.status, 1) << missing.out << missing.err;
  EXPECT_NE(missing.out.find("gpf: tiny: its 3 replicas are finished but not combined"),
            std::string::npos)
      << missing.out;
  EXPECT_FALSE(fs::exists(dir_ / "out" / "combined.json"));
  EXPECT_NE(missing.out.find("--point 2 combines them"), std::string::npos) << missing.out;
  ASSERT_EQ(gpf("sweep s.toml --out out --point 2 --quiet").status, 0);
  EXPECT_TRUE(fs::exists(dir_ / "out" / "combined.json"));
  EXPECT_EQ(gpf("sweep s.toml --out out --status").status, 0);
}

TEST_F(SweepReplicas, AKilledReplicaIsResumed) {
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
replicas = 2
[stats]
pair_range = 5
[output]
checkpoint_every = 0.02
)";
  write_scene("long.toml", scene);
  const fs::path replica = dir_ / "out" / "seed=2";
  // The run the sweep would start for the second replica, killed once it has checkpointed.
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::chdir(dir_.c_str());
    std::freopen("/dev/null", "w", stdout);
    ::execl(GPF_BINARY, GPF_BINARY, "run", "long.toml", "--out", replica.c_str(), "--quiet",
            "--set", "system.seed=2", "--set", "run.replicas=1", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!fs::exists(replica / "checkpoint.gpf") && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run ended before it could be killed";
  ASSERT_TRUE(fs::exists(replica / "checkpoint.gpf"));

  const Outcome o = gpf("sweep long.toml --out out -j 2");
  ASSERT_EQ(o.status, 0) << o.err;
  const json index = read_json(dir_ / "out" / "index.json");
  EXPECT_EQ(index["points"][0]["action"], "started");
  EXPECT_EQ(index["points"][1]["action"], "resumed");
  EXPECT_EQ(index["points"][1]["status"], "finished");
  EXPECT_TRUE(fs::exists(dir_ / "out" / "combined.h5"));
}

TEST_F(SweepReplicas, SeedSweptWithReplicasAndGpfRunAreOneClearError) {
  write_scene("seeds.toml", std::string(kBase) + "[sweep]\n\"system.seed\" = [1, 2]\n");
  const Outcome swept = gpf("sweep seeds.toml --list");
  EXPECT_EQ(swept.status, 2);
  EXPECT_NE(swept.err.find("system.seed"), std::string::npos) << swept.err;
  EXPECT_NE(swept.err.find("run.replicas = 3"), std::string::npos) << swept.err;
  write_scene("plain.toml", kBase);
  const Outcome run = gpf("run plain.toml --out r");
  EXPECT_EQ(run.status, 2);
  EXPECT_NE(run.err.find("gpf sweep"), std::string::npos) << run.err;
  EXPECT_FALSE(fs::exists(dir_ / "r" / "run.h5"));
}

TEST_F(SweepReplicas, AReplicaFolderOfAnotherSceneIsRefused) {
  write_scene("s.toml", kBase);
  ASSERT_EQ(gpf("sweep s.toml --out out --quiet").status, 0);
  // One replica replaced by a run of another e_n under the same folder name.
  fs::remove_all(dir_ / "out" / "seed=8");
  ASSERT_EQ(gpf("run s.toml --out out/seed=8 --quiet --set system.seed=8 --set run.replicas=1 "
                "--set collisions.e_n=0.8")
                .status,
            0);
  const Outcome o = gpf("sweep s.toml --out out");
  EXPECT_NE(o.status, 0);
  EXPECT_NE(o.err.find("collisions.e_n"), std::string::npos) << o.err;
}
