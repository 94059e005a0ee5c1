// SIGTERM, SIGINT and SIGUSR1 stop a run in order: a checkpoint within moments, exit status 3,
// and a resumed run bit-identical to one that was never stopped. Off a terminal (nohup, a batch
// job) the run writes a progress line every output.log_every seconds.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "h5md/h5md_reader.hpp"

#include "cli_test_support.hpp"
#include "run_comparison.hpp"

namespace {

namespace fs = std::filesystem;
using gpf_test::expect_identical_runs;
using gpf_test::read_json;
using gpf_test::read_text;
using gpf_test::same_bits;
using Clock = std::chrono::steady_clock;

// About a second of warm-up and two of sampling on one core: long enough to be stopped in either.
const char* kScene = R"(name = "signals"
[system]
particles = 400
width = 15
area_fraction = 0.4
[collisions]
e_n = 0.9
beta_w = 0.6
[run]
warmup = 3000
sample = 6000
[stats]
pair_range = 5
[output]
trajectory_every = 20.0
log_every = 0.2
)";

class Signals : public gpf_test::ScratchTest {
 protected:
  Signals() : ScratchTest("gpf-test-signals") {}
  void SetUp() override {
    ScratchTest::SetUp();
    write_scene("scene.toml", kScene);
  }

  // Starts argv (argv[0] a path) with stdout and stderr into log; CI unset, like a user's shell.
  pid_t start(const std::vector<std::string>& argv, const fs::path& log) {
    const pid_t pid = ::fork();
    if (pid == 0) {
      ::chdir(dir_.c_str());
      ::unsetenv("CI");
      std::freopen(log.c_str(), "w", stdout);
      ::dup2(::fileno(stdout), 2);
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      ::execv(args[0], args.data());
      ::_exit(127);
    }
    return pid;
  }

  // Waits for the process to end; its exit status, or -signal.
  static int finish(pid_t pid) {
    int status = 0;
    ::waitpid(pid, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
  }

  // Waits (at most 60 s) until ready() holds or the process has ended.
  static bool wait_for(pid_t pid, const std::function<bool()>& ready) {
    const auto until = Clock::now() + std::chrono::seconds(60);
    while (Clock::now() < until) {
      if (ready()) return true;
      int status = 0;
      if (::waitpid(pid, &status, WNOHANG) == pid) return false;  // ended first
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
  }

  int gpf(const std::vector<std::string>& args) {
    std::vector<std::string> argv = {GPF_BINARY};
    argv.insert(argv.end(), args.begin(), args.end());
    return finish(start(argv, dir_ / "gpf.txt"));
  }
};

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

}  // namespace

// `nohup gpf run ... &` as on a login node: its log shows progress lines (stderr is a file, not
// a terminal), and SIGTERM writes the checkpoint and ends the run with status 3 within moments.
TEST_F(Signals, NohupRunLogsProgressAndCheckpointsOnSigterm) {
  // A warm-up of several log intervals (0.2 s) even on a fast machine, so that it logs too.
  ASSERT_EQ(gpf({"run", "scene.toml", "--out", "whole", "--quiet", "--set", "run.warmup=12000"}),
            0);

  const fs::path log = dir_ / "nohup.log", pid_file = dir_ / "gpf.pid";
  // The shell starts gpf in the background under nohup and waits for it, so that its exit
  // status reaches the test.
  const pid_t shell =
      start({"/bin/sh", "-c",
             "nohup '" GPF_BINARY "' run scene.toml --set run.warmup=12000 --out stopped >'" +
                 log.string() + "' 2>&1 & echo $! >'" + pid_file.string() + "'; wait $!"},
            dir_ / "shell.txt");
  // Stopped while sampling, after a few progress lines.
  ASSERT_TRUE(wait_for(shell, [&] {
    const std::string text = read_text(log);
    return text.find(" sample: ") != std::string::npos && count(text, "collisions/particle") >= 3;
  })) << read_text(log);
  const pid_t pid = std::stoi(read_text(pid_file));
  const auto signalled = Clock::now();
  ASSERT_EQ(::kill(pid, SIGTERM), 0);
  EXPECT_EQ(finish(shell), 3) << read_text(log);
  const double seconds = std::chrono::duration<double>(Clock::now() - signalled).count();
  EXPECT_LT(seconds, 5);

  const std::string text = read_text(log);
  // Progress lines: phase, collisions per particle, rate, ETA and the balances so far.
  EXPECT_NE(text.find(" warmup: "), std::string::npos) << text;
  EXPECT_NE(text.find(" collisions/s, ETA "), std::string::npos) << text;
  EXPECT_NE(text.find(", momentum balance "), std::string::npos) << text;
  EXPECT_NE(text.find(", energy balance "), std::string::npos) << text;
  EXPECT_EQ(text.find('\r'), std::string::npos);  // whole lines, no terminal tricks
  EXPECT_NE(text.find("gpf: stopped by SIGTERM while sampling"), std::string::npos) << text;
  EXPECT_NE(text.find("continue with: gpf run --resume stopped"), std::string::npos) << text;
  EXPECT_TRUE(fs::exists(dir_ / "stopped" / "checkpoint.gpf"));
  EXPECT_FALSE(fs::exists(dir_ / "stopped" / "run.h5"));

  ASSERT_EQ(gpf({"run", "--resume", "stopped", "--quiet"}), 0) << read_text(dir_ / "gpf.txt");
  EXPECT_FALSE(fs::exists(dir_ / "stopped" / "checkpoint.gpf"));
  expect_identical_runs(dir_ / "whole" / "run.h5", dir_ / "stopped" / "run.h5", 3);
}

// SIGINT (Ctrl-C) and SIGUSR1 (Slurm's warning ahead of a time limit) do the same, here in the
// warm-up, also with periodic checkpoints switched off.
TEST_F(Signals, SigintAndSigusr1StopTheWarmUpWithACheckpoint) {
  // A warm-up long enough to be caught in, even on a fast machine.
  ASSERT_EQ(gpf({"run", "scene.toml", "--out", "whole", "--quiet", "--set", "run.warmup=12000"}),
            0);
  for (const auto& [signal, name] : {std::pair{SIGINT, "SIGINT"}, std::pair{SIGUSR1, "SIGUSR1"}}) {
    SCOPED_TRACE(name);
    const std::string out = std::string("stopped-") + name;
    const fs::path log = dir_ / (out + ".log");
    const pid_t pid = start({GPF_BINARY, "run", "scene.toml", "--out", out, "--set",
                             "output.checkpoint_every=0", "--set", "run.warmup=12000"},
                            log);
    ASSERT_TRUE(wait_for(pid, [&] {
      return read_text(log).find(" warmup: ") != std::string::npos;
    })) << read_text(log);
    ::kill(pid, signal);
    EXPECT_EQ(finish(pid), 3) << read_text(log);
    const std::string text = read_text(log);
    EXPECT_NE(text.find(std::string("gpf: stopped by ") + name + " in the warm-up"),
              std::string::npos)
        << text;
    ASSERT_TRUE(fs::exists(dir_ / out / "checkpoint.gpf"));
    ASSERT_EQ(gpf({"run", "--resume", out, "--quiet"}), 0) << read_text(dir_ / "gpf.txt");
    expect_identical_runs(dir_ / "whole" / "run.h5", dir_ / out / "run.h5", 3);
  }
}

// SIGHUP (a closed ssh session) stops a run like SIGTERM: within moments, with a checkpoint that
// resumes to the result of the run that was never stopped. (That the run looks between budgets
// of events, whatever its stops, is RunSchedule.PausesBetweenBudgetsWhateverTheStops.)
TEST_F(Signals, SighupStopsTheSamplingWithACheckpoint) {
  ASSERT_EQ(gpf({"run", "scene.toml", "--out", "whole", "--quiet"}), 0);
  const fs::path log = dir_ / "hup.log";
  const pid_t pid = start(
      {GPF_BINARY, "run", "scene.toml", "--out", "hup", "--set", "output.checkpoint_every=0"}, log);
  ASSERT_TRUE(wait_for(pid, [&] { return read_text(log).find(" sample: ") != std::string::npos; }))
      << read_text(log);
  ::kill(pid, SIGHUP);
  EXPECT_EQ(finish(pid), 3) << read_text(log);
  EXPECT_NE(read_text(log).find("gpf: stopped by SIGHUP while sampling"), std::string::npos)
      << read_text(log);
  ASSERT_EQ(gpf({"run", "--resume", "hup", "--quiet"}), 0) << read_text(dir_ / "gpf.txt");
  expect_identical_runs(dir_ / "whole" / "run.h5", dir_ / "hup" / "run.h5", 3);
}

// --quiet silences the progress lines too, and log_every = 0 switches them off.
TEST_F(Signals, QuietOrLogEveryZeroWritesNoProgressLines) {
  const fs::path quiet = dir_ / "quiet.log", off = dir_ / "off.log";
  EXPECT_EQ(finish(start({GPF_BINARY, "run", "scene.toml", "--out", "q", "--quiet", "--set",
                          "run.sample=2000"},
                         quiet)),
            0);
  EXPECT_EQ(read_text(quiet), "");
  EXPECT_EQ(finish(start({GPF_BINARY, "run", "scene.toml", "--out", "o", "--set",
                          "output.log_every=0", "--set", "run.sample=2000"},
                         off)),
            0);
  EXPECT_EQ(read_text(off).find("collisions/particle ("), std::string::npos) << read_text(off);
  EXPECT_NE(read_text(off).find("wrote"), std::string::npos) << read_text(off);
}

// A local sweep that gets SIGTERM (kill, a batch system) passes it on to the runs it started:
// each checkpoints, the sweep ends with status 3, and the same command resumes them to the
// results of a sweep that was never stopped.
TEST_F(Signals, StoppedLocalSweepResumesToTheSameResults) {
  std::ofstream(dir_ / "sweep.toml") << kScene << "[sweep]\n\"collisions.e_n\" = [0.9, 0.95]\n";
  // Warm-ups long enough to be caught in, even on a fast machine.
  ASSERT_EQ(gpf({"sweep", "sweep.toml", "--out", "whole", "-j", "2", "--quiet", "--set",
                 "run.warmup=12000"}),
            0);
  const fs::path log = dir_ / "sweep.log";
  const pid_t pid = start({GPF_BINARY, "sweep", "sweep.toml", "--out", "stopped", "-j", "2",
                           "--set", "run.warmup=12000"},
                          log);
  const fs::path point = dir_ / "stopped" / "e_n=0.9" / "gpf.log";
  ASSERT_TRUE(wait_for(pid, [&] {
    return read_text(point).find(" warmup: ") != std::string::npos;
  })) << read_text(log);
  ::kill(pid, SIGTERM);
  EXPECT_EQ(finish(pid), 3) << read_text(log);
  EXPECT_NE(read_text(log).find("gpf: sweep signals stopped by SIGTERM"), std::string::npos)
      << read_text(log);
  const nlohmann::json index = read_json(dir_ / "stopped" / "index.json");
  for (const auto& p : index["points"]) {
    EXPECT_EQ(p["status"], "pending") << p.dump();
    EXPECT_TRUE(fs::exists(dir_ / "stopped" / p["folder"].get<std::string>() / "checkpoint.gpf"));
  }
  ASSERT_EQ(
      gpf({"sweep", "sweep.toml", "--out", "stopped", "-j", "2", "--set", "run.warmup=12000"}), 0)
      << read_text(dir_ / "gpf.txt");
  for (const auto& p : read_json(dir_ / "stopped" / "index.json")["points"])
    EXPECT_EQ(p["action"], "resumed");
  for (const char* f : {"e_n=0.9", "e_n=0.95"})
    expect_identical_runs(dir_ / "whole" / f / "run.h5", dir_ / "stopped" / f / "run.h5", 3);
}
