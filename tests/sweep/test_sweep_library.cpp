// The sweep library driven directly: the points a [sweep] expands into and their folders,
// commands written for sh and read back by it, Slurm's id lists, and --status of a folder of
// synthetic points, with nothing written.
#include <gtest/gtest.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "scene/scene.hpp"
#include "scene/schema.hpp"
#include "sweep/child_process.hpp"
#include "sweep/sweep_points.hpp"
#include "sweep/sweep_runner.hpp"
#include "sweep/sweep_slurm.hpp"
#include "sweep/sweep_status.hpp"

namespace {

namespace fs = std::filesystem;
using namespace gpf::sweep;

const char* kScene = R"(name = "tiny"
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
[sweep]
"system.area_fraction" = [0.2, 0.3]
"collisions.e_n" = [0.95, 0.9]
)";

class SweepLibrary : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("gpf-test-sweep-lib-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  fs::path dir_;
};

// Every file under dir with its contents.
std::map<std::string, std::string> tree(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) {
      std::ifstream in(e.path());
      files[fs::relative(e.path(), dir).string()] = {std::istreambuf_iterator<char>(in), {}};
    }
  return files;
}

TEST_F(SweepLibrary, PointsAreTheProductOfTheKeysInFoldersUnderTheOutput) {
  const gpf::Sweep sweep = gpf::parse_sweep(kScene, dir_ / "s.toml");
  gpf::SweepOptions options;
  SweepRunner runner(options, sweep, dir_ / "out");
  const std::vector<std::string> folders = {
      "area_fraction=0.2,e_n=0.95", "area_fraction=0.2,e_n=0.9", "area_fraction=0.3,e_n=0.95",
      "area_fraction=0.3,e_n=0.9"};
  ASSERT_EQ(runner.runs().size(), folders.size());
  for (std::size_t i = 0; i < folders.size(); ++i) {
    const PointRun& r = runner.runs()[i];
    EXPECT_EQ(r.index, int(i));
    EXPECT_EQ(r.name, "tiny/" + folders[i]);
    EXPECT_EQ(r.dir, dir_ / "out" / folders[i]);
    EXPECT_EQ(r.status, Status::pending);
  }
  // The point's own scene holds its values; its run is started with them as --set.
  EXPECT_DOUBLE_EQ(runner.runs()[2].point->scene.area_fraction, 0.3);
  EXPECT_DOUBLE_EQ(runner.runs()[2].point->scene.engine.e_n, 0.95);
  std::vector<std::string> conflicts;
  runner.survey(runner.runs()[2], conflicts);
  EXPECT_TRUE(conflicts.empty());
  EXPECT_EQ(runner.runs()[2].action, Action::started);
  const std::vector<std::string> args = runner.run_arguments(runner.runs()[2]);
  const std::vector<std::string> want = {
      "gpf",     "run",   (dir_ / "s.toml").string(), "--out", (dir_ / "out" / folders[2]).string(),
      "--force", "--set", "system.area_fraction=0.3", "--set", "collisions.e_n=0.95"};
  EXPECT_EQ(args, want);

  // A scene without [sweep] is one point, in the output folder itself.
  const std::string plain = std::string(kScene).substr(0, std::string(kScene).find("[sweep]"));
  const gpf::Sweep one = gpf::parse_sweep(plain, dir_ / "p.toml");
  SweepRunner single(options, one, dir_ / "p");
  ASSERT_EQ(single.runs().size(), 1u);
  EXPECT_EQ(single.runs()[0].dir, dir_ / "p");
  EXPECT_EQ(single.runs()[0].name, "tiny");
}

TEST_F(SweepLibrary, ShellQuotedWordsComeBackFromShUnchanged) {
  const std::vector<std::string> words = {
      "plain",   "",        "two words",  "it's", "'",     "''",    "\"",
      "$HOME",   "`id`",    "$(id)",      "a\\b", "*",     "a\nb",  "tab\there",
      "--set=x", "ν = 0.3", "semi;colon", "amp&", "pipe|", "~user", "#hash"};
  for (const std::string& w : words) {
    const Captured c = capture({"/bin/sh", "-c", "printf '%s' " + shell_quote(w)}, 10);
    ASSERT_TRUE(c.started);
    EXPECT_EQ(c.status, 0) << w;
    EXPECT_EQ(c.out, w) << shell_quote(w);
  }
  // Words that need no quotes are left as they are.
  EXPECT_EQ(shell_quote("system.area_fraction=0.3"), "system.area_fraction=0.3");
  EXPECT_EQ(shell_quote("two words"), "'two words'");
  // A whole command line: sh sees the same arguments.
  const Captured all = capture({"/bin/sh", "-c", "printf '%s|' " + command_text(words)}, 10);
  std::string joined;
  for (const std::string& w : words) joined += w + "|";
  EXPECT_EQ(all.out, joined);
}

TEST_F(SweepLibrary, CaptureKillsAProgramThatDoesNotAnswer) {
  const Captured c = capture({"/bin/sh", "-c", "echo started; sleep 30"}, 0.3);
  EXPECT_TRUE(c.started);
  EXPECT_EQ(c.status, -1);
  EXPECT_EQ(c.out, "started\n");
  EXPECT_NE(c.err.find("no answer within"), std::string::npos) << c.err;
  const Captured missing = capture({"gpf-no-such-program"}, 1);
  EXPECT_FALSE(missing.started);
  const Captured failing = capture({"/bin/sh", "-c", "echo why >&2; exit 3"}, 10);
  EXPECT_EQ(failing.status, 3);
  EXPECT_EQ(first_line_of(failing.err), "why");
}

TEST_F(SweepLibrary, SlurmIdListsJoinRuns) {
  EXPECT_EQ(id_list({}), "");
  EXPECT_EQ(id_list({4}), "4");
  EXPECT_EQ(id_list({0, 1, 2, 3, 5, 7, 8}), "0-3,5,7-8");
  EXPECT_EQ(id_list({1, 3, 5}), "1,3,5");
}

TEST_F(SweepLibrary, FirstDifferenceNamesTheKey) {
  const Json a = {{"system", {{"area_fraction", 0.1}, {"width", 9}}}};
  const Json b = {{"system", {{"area_fraction", 0.2}, {"width", 9}}}};
  EXPECT_EQ(first_difference(a, a), "");
  EXPECT_EQ(first_difference(a, b),
            "system.area_fraction = 0.1 in this sweep, 0.2 in the stored run");
  EXPECT_EQ(first_difference(a, Json{{"system", {{"width", 9}}}}),
            "system.area_fraction is missing from the stored run");
}

// --status of a folder with a finished point (summary.json of its scene and a run.h5), a point
// that failed (failed.txt), one not started and one whose folder holds another scene's results.
TEST_F(SweepLibrary, StatusOfSyntheticPointsReadsTheFoldersAndWritesNothing) {
  const gpf::Sweep sweep = gpf::parse_sweep(kScene, dir_ / "s.toml");
  const fs::path out = dir_ / "out";
  const auto finish = [&](int i, const gpf::Scene& scene) {
    const fs::path d = out / sweep.points[std::size_t(i)].folder;
    fs::create_directories(d);
    const Json summary = {{"scene", gpf::schema::scene_json(scene)},
                          {"wall_seconds", 2.5},
                          {"momentum_balance", 1.001},
                          {"momentum_balance_err", 0.002}};
    std::ofstream(d / "summary.json") << summary.dump(2);
    std::ofstream(d / "run.h5") << "not read by --status";
  };
  finish(0, sweep.points[0].scene);
  fs::create_directories(out / sweep.points[1].folder);
  std::ofstream(out / sweep.points[1].folder / kFailedName) << "exit status 1: the disks stalled\n";
  finish(3, sweep.points[2].scene);  // point 2's scene in point 3's folder
  const auto before = tree(out);

  gpf::SweepOptions options;
  SweepRunner runner(options, sweep, out);
  const std::vector<std::string> conflicts = runner.survey();
  ASSERT_EQ(conflicts.size(), 1u);
  EXPECT_NE(conflicts[0].find(sweep.points[3].folder), std::string::npos) << conflicts[0];
  EXPECT_NE(conflicts[0].find("collisions.e_n = 0.9 in this sweep, 0.95 in the stored run"),
            std::string::npos)
      << conflicts[0];

  ::testing::internal::CaptureStdout();
  const int status = sweep_status(sweep, runner);
  const std::string printed = ::testing::internal::GetCapturedStdout();
  EXPECT_EQ(status, gpf::kExitFailure) << printed;  // failures, and nothing queued anywhere
  EXPECT_NE(printed.find("4 points: 1 done, 0 running, 1 pending, 2 failed"), std::string::npos)
      << printed;
  // The table's line of point i: number, state, folder, detail.
  const auto line = [&](int i) {
    const std::string start = "\n   " + std::to_string(i) + "  ";
    const std::size_t at = printed.find(start);
    return at == std::string::npos ? std::string()
                                   : printed.substr(at + 1, printed.find('\n', at + 1) - at - 1);
  };
  const auto expect_line = [&](int i, const std::string& state, const std::string& detail) {
    const std::string l = line(i);
    EXPECT_EQ(l.find(state), 6u) << l;
    EXPECT_NE(l.find(sweep.points[std::size_t(i)].folder), std::string::npos) << l;
    EXPECT_NE(l.find(detail), std::string::npos) << l;
  };
  expect_line(0, "done", "2.5 s, momentum balance 1.0010 +- 0.0020");
  expect_line(1, "failed", "exit status 1: the disks stalled; log: ");
  expect_line(2, "pending", "not queued; not started");
  expect_line(3, "failed", "holds the results of a different scene");
  EXPECT_EQ(runner.runs()[0].status, Status::finished);
  EXPECT_EQ(runner.runs()[1].status, Status::failed);
  EXPECT_EQ(runner.runs()[2].status, Status::pending);
  EXPECT_TRUE(runner.runs()[3].conflict);
  EXPECT_EQ(tree(out), before);
}

TEST_F(SweepLibrary, StoppedExitStatusesLeaveThePointToBeResumed) {
  for (int s : {0, 3, 128 + SIGTERM, 128 + SIGINT, 128 + SIGUSR1, 128 + SIGKILL})
    EXPECT_TRUE(stopped_exit(s)) << s;
  for (int s : {1, 2, 4, 128 + SIGSEGV, 128 + SIGABRT}) EXPECT_FALSE(stopped_exit(s)) << s;
}

}  // namespace
