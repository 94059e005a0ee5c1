// A run killed at arbitrary moments and resumed each time ends bit-identical to the run that
// was never killed: every observable, every time-series point and every trajectory frame.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

#include "engine/simulation.hpp"
#include "h5md/h5md_reader.hpp"

#include "cli_test_support.hpp"
#include "run_comparison.hpp"

namespace {

namespace fs = std::filesystem;
using gpf_test::expect_identical_runs;
using gpf_test::probe_movie;
using gpf_test::same_bits;

const char* kScene = R"(name = "resume"
[system]
particles = 400
width = 15
area_fraction = 0.4
[collisions]
e_n = 0.9
beta_w = 0.6
[run]
warmup = 400
sample = 2500
[stats]
pair_range = 5
[output]
trajectory_every = 2.0
checkpoint_every = 0.02
)";

class Resume : public gpf_test::ScratchTest {
 protected:
  Resume() : ScratchTest("gpf-test-resume") {}
  void SetUp() override {
    ScratchTest::SetUp();
    write_scene("scene.toml", kScene);
  }

  // Starts gpf with args; kills it after `kill_after` seconds (unless negative), or as soon as
  // `kill_when` exists (unless empty). Returns the exit status, or -SIGKILL when it was killed.
  int gpf(const std::vector<std::string>& args, double kill_after = -1,
          const fs::path& kill_when = {}) {
    const pid_t pid = ::fork();
    if (pid == 0) {
      std::vector<char*> argv{const_cast<char*>(GPF_BINARY)};
      for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      std::freopen("/dev/null", "w", stdout);
      ::execv(GPF_BINARY, argv.data());
      ::_exit(127);
    }
    int status = 0;
    if (kill_after >= 0 || !kill_when.empty()) {
      // A file condition waits at most 60 s: a loaded machine slows the run, not the test logic.
      const double limit = kill_when.empty() ? kill_after : 60.0;
      const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(limit);
      while (std::chrono::steady_clock::now() < until) {
        if (::waitpid(pid, &status, WNOHANG) == pid)
          return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        if (!kill_when.empty() && fs::exists(kill_when)) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
      }
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      return -SIGKILL;
    }
    ::waitpid(pid, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
};

// A kill can land after a run has written its files but before the process exits. The run
// removes its checkpoint last, once summary.json is in place: a killed run without one finished.
bool finished(const fs::path& out) {
  return !fs::exists(out / "checkpoint.gpf") && fs::exists(out / "summary.json");
}

}  // namespace

TEST_F(Resume, KilledAndResumedRunMatchesTheUnkilledOneBitForBit) {
  const std::string scene = (dir_ / "scene.toml").string();
  ASSERT_EQ(gpf({"run", scene, "--out", (dir_ / "whole").string(), "--quiet"}), 0);

  const fs::path killed = dir_ / "killed";
  // First session: killed in the warm-up, as soon as its first checkpoint is on disk.
  ASSERT_EQ(gpf({"run", scene, "--out", killed.string(), "--quiet"}, -1, killed / "checkpoint.gpf"),
            -SIGKILL);
  ASSERT_TRUE(fs::exists(killed / "checkpoint.gpf"));
  ASSERT_FALSE(fs::exists(killed / "run.h5"));
  // Then resumed and killed again at other moments (warm-up, sampling), then to the end.
  int sessions = 1, status = -SIGKILL;
  for (double after : {0.12, 0.2, 0.33}) {
    status = gpf({"run", "--resume", killed.string(), "--quiet"}, after);
    ++sessions;
    if (status == -SIGKILL && finished(killed)) status = 0;
    if (status != -SIGKILL) break;
  }
  if (status == -SIGKILL) status = gpf({"run", "--resume", killed.string(), "--quiet"}), ++sessions;
  ASSERT_EQ(status, 0);
  EXPECT_GE(sessions, 3);                               // the run really was cut several times
  EXPECT_FALSE(fs::exists(killed / "checkpoint.gpf"));  // finished runs leave no checkpoint
  expect_identical_runs(dir_ / "whole" / "run.h5", killed / "run.h5", 10);
}

std::string file_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST_F(Resume, RenderedFramesContinueTheirNumberingAndColours) {
  const std::string scene = (dir_ / "scene.toml").string();
  const std::vector<std::string> render = {
      "--set", "render.every=4",     "--set",  "render.width=80",
      "--set", "render.height=48",   "--set",  "output.trajectory_every=0",
      "--set", "movie.enabled=true", "--quiet"};
  auto with = [&](std::vector<std::string> args) {
    args.insert(args.end(), render.begin(), render.end());
    return args;
  };
  ASSERT_EQ(gpf(with({"run", scene, "--out", (dir_ / "whole").string()})), 0);
  const fs::path killed = dir_ / "killed";
  ASSERT_EQ(gpf(with({"run", scene, "--out", killed.string()}), -1, killed / "checkpoint.gpf"),
            -SIGKILL);
  ASSERT_TRUE(fs::exists(killed / "checkpoint.gpf"));
  std::size_t before_resume = 0;
  for (const auto& e : fs::directory_iterator(killed / "frames")) (void)e, ++before_resume;
  ASSERT_EQ(gpf({"run", "--resume", killed.string(), "--quiet"}), 0);
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir_ / "whole" / "frames"))
    names.push_back(e.path().filename().string());
  ASSERT_GT(names.size(), 5u);
  std::size_t in_killed = 0;
  for (const auto& e : fs::directory_iterator(killed / "frames")) (void)e, ++in_killed;
  EXPECT_EQ(in_killed, names.size());
  EXPECT_LT(before_resume, names.size());  // the resumed session drew frames of its own
  // Same numbers, same pixels: the resumed run redrew what came after its checkpoint with the
  // colour range of the first frame.
  for (const auto& n : names)
    EXPECT_EQ(file_bytes(dir_ / "whole" / "frames" / n), file_bytes(killed / "frames" / n)) << n;
  // The movie is encoded in parts that end at checkpoints and joined at the end, so the
  // resumed run's movie has the frames of both sessions, like the uninterrupted one.
  EXPECT_FALSE(fs::exists(killed / "movie.mp4.part"));
  EXPECT_EQ(probe_movie(killed / "movie.mp4").frames, long(names.size()));
  EXPECT_EQ(probe_movie(dir_ / "whole" / "movie.mp4").frames, long(names.size()));
}

// Without PNG files the movie is all there is: a run killed several times still ends with a
// movie of every frame, like the uninterrupted run's.
TEST_F(Resume, MovieWithoutPngFramesHoldsEveryFrameAfterResumes) {
  const std::string scene = (dir_ / "scene.toml").string();
  const std::vector<std::string> render = {
      "--set",  "render.every=4",     "--set", "render.width=80",
      "--set",  "render.height=48",   "--set", "output.trajectory_every=0",
      "--set",  "movie.enabled=true", "--set", "render.frames=false",
      "--quiet"};
  auto with = [&](std::vector<std::string> args) {
    args.insert(args.end(), render.begin(), render.end());
    return args;
  };
  ASSERT_EQ(gpf(with({"run", scene, "--out", (dir_ / "whole").string()})), 0);
  const long frames = probe_movie(dir_ / "whole" / "movie.mp4").frames;
  ASSERT_GT(frames, 5);
  EXPECT_FALSE(fs::exists(dir_ / "whole" / "frames"));
  const fs::path killed = dir_ / "killed";
  ASSERT_EQ(gpf(with({"run", scene, "--out", killed.string()}), -1, killed / "checkpoint.gpf"),
            -SIGKILL);
  int status = gpf({"run", "--resume", killed.string(), "--quiet"}, 0.15);
  if (status == -SIGKILL && finished(killed)) status = 0;
  if (status == -SIGKILL) status = gpf({"run", "--resume", killed.string(), "--quiet"});
  ASSERT_EQ(status, 0);
  EXPECT_EQ(probe_movie(killed / "movie.mp4").frames, frames);
  EXPECT_FALSE(fs::exists(killed / "movie-parts"));
  EXPECT_FALSE(fs::exists(killed / "frames"));
}

TEST_F(Resume, CoMovingFramesPanelsAndSpaceTimeContinueAsIfUninterrupted) {
  // The frames' own state (co-moving offset, the panels' window, the diagram's rows) is in the
  // checkpoint: a resumed run's frames and diagram are byte for byte those of a whole run.
  const std::string scene = (dir_ / "scene.toml").string();
  const std::vector<std::string> render = {
      "--set",  "render.every=4",
      "--set",  "render.width=120",
      "--set",  "render.height=72",
      "--set",  "output.trajectory_every=0",
      "--set",  "render.comoving=true",
      "--set",  "render.spacetime=true",
      "--set",  "render.window=5",
      "--set",  "render.panels=[{kind=\"pdf_ux\",bins=[1,9]},{kind=\"T\"}]",
      "--quiet"};
  auto with = [&](std::vector<std::string> args) {
    args.insert(args.end(), render.begin(), render.end());
    return args;
  };
  ASSERT_EQ(gpf(with({"run", scene, "--out", (dir_ / "whole").string()})), 0);
  const fs::path killed = dir_ / "killed";
  ASSERT_EQ(gpf(with({"run", scene, "--out", killed.string()}), -1, killed / "checkpoint.gpf"),
            -SIGKILL);
  ASSERT_EQ(gpf({"run", "--resume", killed.string(), "--quiet"}), 0);
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir_ / "whole" / "frames"))
    names.push_back(e.path().filename().string());
  ASSERT_GT(names.size(), 5u);
  for (const auto& n : names)
    EXPECT_TRUE(file_bytes(dir_ / "whole" / "frames" / n) == file_bytes(killed / "frames" / n))
        << n;
  ASSERT_TRUE(fs::exists(dir_ / "whole" / "spacetime.png"));
  EXPECT_TRUE(file_bytes(dir_ / "whole" / "spacetime.png") == file_bytes(killed / "spacetime.png"));
}

// One flipped bit anywhere in a checkpoint (here in the middle, in the engine's state) must be
// refused with an error, not resumed from: without the checksum such a file restored a wrong
// state silently, or let the engine index out of bounds.
TEST_F(Resume, ACheckpointWithAFlippedBitIsRefused) {
  const fs::path out = dir_ / "flipped";
  const fs::path checkpoint = out / "checkpoint.gpf";
  ASSERT_EQ(gpf({"run", (dir_ / "scene.toml").string(), "--out", out.string(), "--quiet"}, -1,
                checkpoint),
            -SIGKILL);
  std::string bytes = file_bytes(checkpoint);
  ASSERT_GT(bytes.size(), 10000u);
  const std::string intact = bytes;
  bytes[bytes.size() / 2] ^= 0x04;
  std::ofstream(checkpoint, std::ios::binary) << bytes;
  EXPECT_EQ(gpf({"run", "--resume", out.string(), "--quiet"}), 1);
  // The intact file still resumes, so it was the flipped bit that was refused.
  std::ofstream(checkpoint, std::ios::binary) << intact;
  EXPECT_EQ(gpf({"run", "--resume", out.string(), "--quiet"}), 0);
}

TEST_F(Resume, NothingToResumeOrCorruptCheckpointIsAClearError) {
  EXPECT_EQ(gpf({"run", "--resume", (dir_ / "nowhere").string(), "--quiet"}), 1);
  fs::create_directories(dir_ / "bad");
  std::ofstream(dir_ / "bad" / "checkpoint.gpf") << "GPFCHECK but then garbage";
  EXPECT_EQ(gpf({"run", "--resume", (dir_ / "bad").string(), "--quiet"}), 1);
}
