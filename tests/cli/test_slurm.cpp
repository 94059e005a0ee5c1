// gpf sweep --slurm against a real Slurm: the one-node cluster of scripts/local-slurm.sh
// (Debian's slurmctld, slurmd and munge), started and stopped by each test.
//
// - A sweep submitted with a one-minute time limit: Slurm's warning (SIGUSR1, --signal=B:USR1@120)
//   stops the long point, which checkpoints and is requeued, and every point ends bit for bit as
//   in a local gpf sweep -j 2.
// - Every command of docs/cluster.md, run as written, in a folder laid out like the repository.
//
// Skipped (GTEST_SKIP, with the reason) only when Slurm cannot start here: its packages are
// missing, or the daemons do not start for a user who is not root. As root (CI) a cluster that
// does not start is a failure.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "h5md/h5md_reader.hpp"

#include "cli_test_support.hpp"
#include "run_comparison.hpp"

namespace {

namespace fs = std::filesystem;
using gpf_test::expect_identical_runs;
using gpf_test::read_text;
using gpf_test::same_bits;
using Clock = std::chrono::steady_clock;

struct Shell {
  int status = -1;
  std::string out;  // stdout and stderr
};

// Runs a bash command line; stdout and stderr together.
Shell sh(const std::string& command) {
  Shell r;
  const std::string full = "bash -c " + std::string("'") +
                           std::regex_replace(command, std::regex("'"), "'\\''") + "' 2>&1";
  FILE* p = ::popen(full.c_str(), "r");
  if (!p) return r;
  char buffer[4096];
  std::size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, p)) > 0) r.out.append(buffer, n);
  const int rc = ::pclose(p);
  r.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  return r;
}

bool port_free(int port) {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(std::uint16_t(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const bool ok = ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  ::close(s);
  return ok;
}

// Two free ports in a row (slurmctld's, then slurmd's), so that test runs side by side and a
// Slurm already on the machine are left alone.
int free_port_pair() {
  std::mt19937 random(std::random_device{}());
  for (int attempt = 0; attempt < 200; ++attempt) {
    const int p = 20000 + int(random() % 30000);
    if (port_free(p) && port_free(p + 1)) return p;
  }
  return 16817;
}

class LocalSlurm : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = gpf_test::fresh_test_dir("gpf-test-slurm");
    // munge's socket path must stay short (108 bytes): the state has a folder of its own.
    state_ = fs::temp_directory_path() / ("gpf-slurm-" + std::to_string(::getpid()));
    const Shell tools = sh("command -v munged slurmctld slurmd sbatch squeue scontrol sinfo");
    if (tools.status != 0)
      GTEST_SKIP() << "Slurm is not installed (found only: " << tools.out
                   << "); scripts/install-deps.sh installs slurmctld slurmd slurm-client munge";
    const int port = free_port_pair();
    env_ = "GPF_SLURM_STATE='" + state_.string() + "' GPF_SLURM_PORT=" + std::to_string(port) + " ";
    const Shell start = sh(env_ + "'" GPF_SOURCE_DIR "/scripts/local-slurm.sh' start");
    if (start.status != 0) {
      if (::geteuid() == 0) FAIL() << "scripts/local-slurm.sh start failed as root:\n" << start.out;
      GTEST_SKIP() << "Slurm cannot start for this user (not root):\n" << start.out;
    }
    started_ = true;
    ::setenv("SLURM_CONF", (state_ / "slurm.conf").c_str(), 1);
    ::unsetenv("CI");  // the tasks inherit the environment: a normal user's
  }

  void TearDown() override {
    if (started_) {
      if (HasFailure())
        std::cerr << sh("tail -n 30 '" + state_.string() + "'/*.log; squeue -t all -r").out;
      const Shell stop = sh(env_ + "'" GPF_SOURCE_DIR "/scripts/local-slurm.sh' stop");
      EXPECT_EQ(stop.status, 0) << stop.out;
      EXPECT_FALSE(fs::exists(state_)) << "stop leaves the state folder";
      ::unsetenv("SLURM_CONF");
    }
    std::error_code ec;
    if (!HasFailure()) fs::remove_all(dir_, ec);
  }

  // A requeued task waits 2 minutes before it may start again (Slurm's own delay); the tests
  // let such tasks start after 3 s instead. Not at once: a task started again within the second
  // its previous run was killed is refused by slurmd (its credential was revoked in that second)
  // and ends FAILED. Returns how many it released.
  int release_requeued() {
    const Shell q = sh("squeue --noheader --array --states=PD --format='%i %r'");
    int n = 0;
    std::istringstream lines(q.out);
    std::string id, reason;
    std::set<std::string> waiting;
    while (lines >> id >> reason) {
      if (reason != "BeginTime") continue;
      waiting.insert(id);
      const auto since = requeued_.try_emplace(id, Clock::now()).first->second;
      if (Clock::now() - since < std::chrono::seconds(3)) continue;
      if (sh("scontrol update JobId=" + id + " StartTime=now").status == 0) ++n;
    }
    for (auto it = requeued_.begin(); it != requeued_.end();)
      it = waiting.count(it->first) ? std::next(it) : requeued_.erase(it);
    return n;
  }
  std::map<std::string, Clock::time_point> requeued_;  // task: seen waiting since

  fs::path dir_, state_;
  std::string env_;
  bool started_ = false;
};

// Six points; the last one samples long enough (some 20 s of a core) to be stopped while it runs.
const char* kScene = R"(name = "slurm-test"
[system]
particles = 200
width = 11
area_fraction = 0.3
[collisions]
e_n = 0.9
[run]
warmup = 500
sample = 2000
[stats]
bins = 6
pair_range = 4
[sweep]
"run.sample" = [2000, 3000, 4000, 5000, 6000, 300000]
)";

}  // namespace

TEST_F(LocalSlurm, TimeLimitedSweepIsRequeuedAndMatchesALocalSweepBitForBit) {
  std::ofstream(dir_ / "sweep.toml") << kScene;
  const std::string gpf = std::string("cd '") + dir_.string() + "' && '" GPF_BINARY "' ";
  const Shell submit = sh(gpf + "sweep sweep.toml --out slurm --slurm --sbatch --time=1");
  ASSERT_EQ(submit.status, 0) << submit.out;
  // MaxArraySize = 4 in the local cluster: six points are two arrays (0-3, and 4-5 as 0-1).
  const std::regex submitted("submitted job array ([0-9]+) \\(tasks ([^)]*)\\)");
  std::vector<std::string> jobs, tasks;
  for (std::sregex_iterator m(submit.out.begin(), submit.out.end(), submitted), end; m != end; ++m)
    jobs.push_back((*m)[1]), tasks.push_back((*m)[2]);
  ASSERT_EQ(tasks, (std::vector<std::string>{"0-3", "0-1"})) << submit.out;
  const std::string long_task = jobs[1] + "_1";  // point 5 = offset 4 + task 1
  const fs::path long_log = dir_ / "slurm" / "slurm" / "point-5.log";

  // The reference, meanwhile: the same points on this machine, two at a time.
  const pid_t local = ::fork();
  if (local == 0) {
    ::execl("/bin/sh", "sh", "-c", (gpf + "sweep sweep.toml --out local -j 2 --quiet").c_str(),
            static_cast<char*>(nullptr));
    ::_exit(127);
  }

  // Watch with --status (exit 4 while Slurm still runs or queues points) until all are done.
  // The one-minute limit makes Slurm send the warning (SIGUSR1) at its first check of a task
  // that runs long enough, within 30 s; so that the test does not depend on this machine's
  // speed, the long point also gets the same signal the same way (to the batch shell) as soon
  // as its run has begun.
  Shell status;
  int released = 0;
  bool signalled = false;
  const auto deadline = Clock::now() + std::chrono::minutes(8);
  for (auto next_status = Clock::now(); Clock::now() < deadline;) {
    if (!signalled && read_text(long_log).find(": started (") != std::string::npos) {
      std::this_thread::sleep_for(std::chrono::seconds(1));
      const Shell s = sh("scancel --signal=USR1 --batch " + long_task);
      ASSERT_EQ(s.status, 0) << s.out;
      signalled = true;
    }
    released += release_requeued();
    if (Clock::now() >= next_status) {
      status = sh(gpf + "sweep sweep.toml --out slurm --status");
      if (status.status != 4) break;
      next_status = Clock::now() + std::chrono::seconds(3);
    }
    std::this_thread::sleep_for(std::chrono::seconds(1));
  }
  EXPECT_EQ(status.status, 0) << status.out;
  EXPECT_NE(status.out.find("6 points: 6 done, 0 running, 0 pending, 0 failed"), std::string::npos)
      << status.out;
  int local_status = 0;
  ::waitpid(local, &local_status, 0);
  ASSERT_TRUE(WIFEXITED(local_status) && WEXITSTATUS(local_status) == 0);

  // The long point was stopped by the warning and requeued, at least once, and resumed from its
  // checkpoint.
  const std::string log = read_text(long_log);
  EXPECT_NE(log.find("gpf: stopped by SIGUSR1"), std::string::npos) << log;
  EXPECT_NE(log.find("stopped by SIGUSR1 (exit status 3); requeueing"), std::string::npos) << log;
  EXPECT_NE(log.find("restart 1) on"), std::string::npos) << log;
  EXPECT_NE(log.find(": resumed (gpf run --resume"), std::string::npos) << log;
  EXPECT_GE(released, 1);

  for (const auto& p : gpf_test::read_json(dir_ / "local" / "index.json")["points"]) {
    const std::string folder = p["folder"];
    expect_identical_runs(dir_ / "local" / folder / "run.h5", dir_ / "slurm" / folder / "run.h5",
                          std::nullopt);
  }
}

// docs/cluster.md: every ```sh block, in order, in one bash session (set -e) inside a folder
// laid out like the repository (build/gpf, scripts/, scenes/fig1-smooth.toml), with the paper's
// fig1-smooth sweep cut to seconds and `sleep 60` cut to `sleep 1`. The blocks start and stop
// this test's own cluster (GPF_SLURM_STATE, GPF_SLURM_PORT).
TEST_F(LocalSlurm, EveryCommandOfClusterMdRuns) {
  const std::string doc = read_text(fs::path(GPF_SOURCE_DIR) / "docs" / "cluster.md");
  std::string script = "set -euo pipefail\n";
  int blocks = 0;
  for (std::size_t at = doc.find("```sh\n"); at != std::string::npos;
       at = doc.find("```sh\n", at)) {
    const std::size_t from = at + 6, to = doc.find("```\n", from);
    ASSERT_NE(to, std::string::npos);
    script += doc.substr(from, to - from);
    ++blocks;
    at = to + 4;
  }
  ASSERT_GE(blocks, 5);
  script = std::regex_replace(script, std::regex("sleep 60"), "sleep 1");

  const fs::path repo = dir_ / "repo";
  fs::create_directories(repo / "build");
  fs::create_directories(repo / "scenes");
  fs::create_directory_symlink(fs::path(GPF_SOURCE_DIR) / "scripts", repo / "scripts");
  fs::create_symlink(GPF_BINARY, repo / "build" / "gpf");
  // fig1-smooth.toml with its keys and walls, at N = 200 and a few thousand collisions.
  std::string fig1 = read_text(fs::path(GPF_SOURCE_DIR) / "scenes" / "fig1-smooth.toml");
  fig1 = std::regex_replace(fig1, std::regex("particles = [0-9]+"), "particles = 200");
  fig1 = std::regex_replace(fig1, std::regex("bins = 18"), "bins = 18\npair_range = 3");
  fig1 = std::regex_replace(fig1, std::regex("warmup = \"auto\""), "warmup = 300");
  fig1 = std::regex_replace(fig1, std::regex("\nsample = [0-9e.]+"), "\nsample = 3000");
  fig1 = std::regex_replace(fig1, std::regex("\"system.area_fraction\" = \\[[^\\]]*\\]"),
                            "\"system.area_fraction\" = [0.1, 0.3, 0.5]");
  std::ofstream(repo / "scenes" / "fig1-smooth.toml") << fig1;
  std::ofstream(dir_ / "doc.sh") << script;
  // The cluster the blocks start is this test's: stop the fixture's first.
  ASSERT_EQ(sh(env_ + "'" GPF_SOURCE_DIR "/scripts/local-slurm.sh' stop").status, 0);
  const Shell run =
      sh("cd '" + repo.string() + "' && " + env_ + "bash '" + (dir_ / "doc.sh").string() + "'");
  if (std::getenv("GPF_TEST_VERBOSE")) std::cout << run.out;
  EXPECT_EQ(run.status, 0) << run.out;
  EXPECT_NE(run.out.find("gpf: submitted job array"), std::string::npos) << run.out;
  EXPECT_TRUE(fs::exists(repo / "renders" / "fig1-smooth" / "figures" / "figures.json")) << run.out;
  // The blocks end with `local-slurm.sh stop`; the fixture's own stop finds nothing to do.
  EXPECT_FALSE(fs::exists(state_)) << run.out;
}
