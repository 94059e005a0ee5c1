// gpf used as a hostile user would: two runs into one folder, stale checkpoints,
// links planted in the output folder, files gpf did not write, a full disk, scenes that can
// never finish, runaway output, damaged results. Each ends in one clear error or a correct
// result; none in a crash, a hang or mixed files.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "h5md/h5md_reader.hpp"

#include "cli_test_support.hpp"

namespace {

namespace fs = std::filesystem;
using gpf_test::read_text;
using gpf_test::same_bits;

// About two seconds of engine time: long enough to be caught running.
const char* kScene = R"(name = "robust"
[system]
particles = 200
width = 12
area_fraction = 0.3
seed = 3
[run]
warmup = 200
sample = 12000
[output]
trajectory_every = 1.0
checkpoint_every = 0.05
)";

// A fraction of a second.
const char* kShortScene = R"(name = "short"
[system]
particles = 100
width = 11
area_fraction = 0.3
[run]
warmup = 20
sample = 60
[output]
trajectory_every = 2.0
checkpoint_every = 0
)";

struct Result {
  int status = -1;  // exit status; -signal if killed by a signal; -1000 if it ran out of time
  std::string err;
};

class Robustness : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = gpf_test::fresh_test_dir("gpf-test-robust");
    std::ofstream(dir_ / "scene.toml") << kScene;
    std::ofstream(dir_ / "short.toml") << kShortScene;
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  // Starts gpf with args in dir_, stderr to a file of its own; `limit` sets RLIMIT_FSIZE (bytes).
  pid_t start(const std::vector<std::string>& args, long limit = -1) {
    const fs::path err = dir_ / ("stderr-" + std::to_string(++count_) + ".txt");
    const pid_t pid = ::fork();
    if (pid == 0) {
      if (::chdir(dir_.c_str()) != 0) ::_exit(126);
      std::freopen("/dev/null", "w", stdout);
      std::freopen(err.c_str(), "w", stderr);
      if (limit >= 0) {
        // A write beyond the limit fails with EFBIG, as one on a full disk with ENOSPC.
        ::signal(SIGXFSZ, SIG_IGN);
        const rlimit r{rlim_t(limit), rlim_t(limit)};
        ::setrlimit(RLIMIT_FSIZE, &r);
      }
      std::vector<char*> argv{const_cast<char*>(GPF_BINARY)};
      for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      ::unsetenv("CI");
      ::execv(GPF_BINARY, argv.data());
      ::_exit(127);
    }
    errs_[pid] = err;
    return pid;
  }

  // Waits for pid at most `seconds`; kills it then (the test fails: gpf must end by itself).
  Result finish(pid_t pid, double seconds = 60) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    int status = 0;
    Result r;
    for (;;) {
      if (::waitpid(pid, &status, WNOHANG) == pid) {
        r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
        break;
      }
      if (std::chrono::steady_clock::now() > until) {
        ::kill(pid, SIGKILL);
        ::waitpid(pid, &status, 0);
        r.status = -1000;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    r.err = read_text(errs_[pid]);
    return r;
  }

  Result gpf(const std::vector<std::string>& args, double seconds = 60, long limit = -1) {
    return finish(start(args, limit), seconds);
  }

  // Kills pid once `file` exists (at most 60 s later).
  void kill_when(pid_t pid, const fs::path& file) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (!fs::exists(file) && std::chrono::steady_clock::now() < until)
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
  }

  // A run of scene.toml into `out`, killed as soon as its first checkpoint is on disk.
  void killed_run(const std::string& out, std::vector<std::string> more = {}) {
    std::vector<std::string> args{"run", "scene.toml", "--out", out, "--quiet"};
    args.insert(args.end(), more.begin(), more.end());
    kill_when(start(args), dir_ / out / "checkpoint.gpf");
    ASSERT_TRUE(fs::exists(dir_ / out / "checkpoint.gpf"));
  }

  fs::path dir_;
  int count_ = 0;
  std::map<pid_t, fs::path> errs_;
};

// One line, "gpf: error: ..." (or "gpf plot: error: ..."), holding every part.
void expect_one_error_line(const Result& r, const std::vector<std::string>& parts) {
  EXPECT_EQ(r.err.rfind("gpf", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(": error: "), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  for (const auto& p : parts) EXPECT_NE(r.err.find(p), std::string::npos) << p << "\n" << r.err;
}

void expect_same_trajectory(const fs::path& a, const fs::path& b) {
  const gpf::H5mdReader ra(a), rb(b);
  ASSERT_EQ(ra.frames(), rb.frames());
  ASSERT_GT(ra.frames(), 10u);
  gpf::Snapshot fa, fb;
  for (std::size_t k = 0; k < ra.frames(); ++k) {
    EXPECT_EQ(ra.read_frame(k, fa), rb.read_frame(k, fb));
    EXPECT_TRUE(same_bits(fa.x, fb.x) && same_bits(fa.vy, fb.vy)) << "frame " << k;
  }
  EXPECT_EQ(ra.parameters()->seed, rb.parameters()->seed);
}

// ---- 1: two runs into one folder -------------------------------------------------------------

TEST_F(Robustness, ASecondRunIntoAFolderInUseIsRefusedAndTheFirstKeepsItsResults) {
  ASSERT_EQ(gpf({"run", "scene.toml", "--out", "alone", "--quiet"}).status, 0);
  const pid_t first = start({"run", "scene.toml", "--out", "two", "--quiet"});
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!fs::exists(dir_ / "two" / "gpf-manifest.json") &&
         std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  const Result second =
      gpf({"run", "scene.toml", "--out", "two", "--quiet", "--set", "system.seed=4"});
  const Result resume = gpf({"run", "--resume", "two", "--quiet"});
  EXPECT_EQ(finish(first).status, 0);
  EXPECT_EQ(second.status, 1);
  expect_one_error_line(
      second, {"two is in use by another gpf run (pid " + std::to_string(first) + " on host ",
               "use another --out"});
  EXPECT_EQ(resume.status, 1);  // a live run is never resumed under it
  EXPECT_NE(resume.err.find("is in use by another gpf run"), std::string::npos) << resume.err;
  // Every frame is the first run's: the same bits as the run that was alone.
  expect_same_trajectory(dir_ / "two" / "run.h5", dir_ / "alone" / "run.h5");
  EXPECT_FALSE(fs::exists(dir_ / "two" / "gpf.lock"));
}

// ---- 2: stale checkpoints, --force, resume that never pads ------------------------------------

TEST_F(Robustness, ANewRunRefusesAnotherRunsCheckpointAndForceRemovesIt) {
  killed_run("k");
  const Result refused =
      gpf({"run", "scene.toml", "--out", "k", "--quiet", "--set", "system.seed=4"});
  EXPECT_EQ(refused.status, 2);
  expect_one_error_line(refused, {"k holds an unfinished run of robust with a checkpoint",
                                  "gpf run --resume k continues it", "--force"});
  // --force removes the old run (its checkpoint with it); killed before a checkpoint of its own,
  // the new run leaves nothing to resume, and certainly nothing padded with zeros.
  const std::string old_manifest = read_text(dir_ / "k" / "gpf-manifest.json");
  const pid_t forced = start({"run", "scene.toml", "--out", "k", "--quiet", "--force", "--set",
                              "system.seed=4", "--set", "output.checkpoint_every=1000"});
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (read_text(dir_ / "k" / "gpf-manifest.json") == old_manifest &&
         std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // some frames of its own
  ::kill(forced, SIGKILL);
  finish(forced);
  EXPECT_FALSE(fs::exists(dir_ / "k" / "checkpoint.gpf"));
  const Result resume = gpf({"run", "--resume", "k", "--quiet"});
  EXPECT_EQ(resume.status, 1);
  expect_one_error_line(resume, {"no checkpoint to resume from"});
  EXPECT_FALSE(fs::exists(dir_ / "k" / "run.h5"));
}

TEST_F(Robustness, AResumeRefusesATrajectoryThatIsNotTheCheckpoints) {
  killed_run("k");
  const fs::path spool = dir_ / "k" / "trajectory.partial";
  const std::string frames = read_text(spool);
  ASSERT_GT(frames.size(), 64u);
  // Frames of another run, of the same length: one byte differs.
  std::string other = frames;
  other[40] = char(other[40] ^ 1);
  std::ofstream(spool, std::ios::binary) << other;
  Result r = gpf({"run", "--resume", "k", "--quiet"});
  EXPECT_EQ(r.status, 1);
  expect_one_error_line(r, {"trajectory.partial: its first", "are not those the checkpoint counted",
                            "the run cannot be resumed"});
  // Cut short: once padded with zeros up to the length the checkpoint counts.
  std::ofstream(spool, std::ios::binary) << frames.substr(0, frames.size() / 2);
  r = gpf({"run", "--resume", "k", "--quiet"});
  EXPECT_EQ(r.status, 1);
  expect_one_error_line(
      r, {"trajectory.partial: it holds", "the checkpoint counts", "the run cannot be resumed"});
  EXPECT_EQ(fs::file_size(spool), frames.size() / 2);
  EXPECT_FALSE(fs::exists(dir_ / "k" / "run.h5"));
  // As it was, it resumes.
  std::ofstream(spool, std::ios::binary) << frames;
  EXPECT_EQ(gpf({"run", "--resume", "k", "--quiet"}).status, 0);
}

TEST_F(Robustness, AFinishedRunIsReplacedOnlyWithForce) {
  ASSERT_EQ(gpf({"run", "short.toml", "--out", "done", "--quiet"}).status, 0);
  const auto id = nlohmann::json::parse(read_text(dir_ / "done" / "gpf-manifest.json"))["run"];
  const Result again = gpf({"run", "short.toml", "--out", "done", "--quiet"});
  EXPECT_EQ(again.status, 2);
  expect_one_error_line(
      again, {"done holds the results of a finished run of short", "done/run.h5", "--force"});
  EXPECT_EQ(gpf({"run", "short.toml", "--out", "done", "--quiet", "--force"}).status, 0);
  const auto manifest = nlohmann::json::parse(read_text(dir_ / "done" / "gpf-manifest.json"));
  EXPECT_NE(manifest["run"], id);
  EXPECT_EQ(manifest["state"], "finished");
}

// ---- 11: --resume and the arguments it would ignore ---------------------------------------------

TEST_F(Robustness, ResumeRefusesArgumentsItWouldIgnore) {
  killed_run("k");
  for (const std::vector<std::string>& more :
       {std::vector<std::string>{"--set", "collisions.e_n=0.5"},
        {"--out", "elsewhere"},
        {"--force"}}) {
    std::vector<std::string> args{"run", "--resume", "k", "--quiet"};
    args.insert(args.end(), more.begin(), more.end());
    const Result r = gpf(args);
    EXPECT_EQ(r.status, 2) << more[0];
    expect_one_error_line(r, {"--resume continues a run exactly as it was started",
                              "would ignore " + more[0], "only --gl and --quiet"});
  }
  EXPECT_FALSE(fs::exists(dir_ / "elsewhere"));
  EXPECT_EQ(gpf({"run", "--resume", "k", "--quiet"}).status, 0);
  EXPECT_TRUE(fs::exists(dir_ / "k" / "run.h5"));
}

// ---- 8: links in the output folder ----------------------------------------------------------

TEST_F(Robustness, LinksInTheOutputFolderAreNeverFollowed) {
  std::ofstream(dir_ / "target") << "precious";
  fs::create_directories(dir_ / "s");
  fs::create_symlink(dir_ / "target", dir_ / "s" / "trajectory.partial");
  fs::create_symlink(dir_ / "target", dir_ / "s" / "run.h5.partial");
  Result r = gpf({"run", "short.toml", "--out", "s", "--quiet"});
  EXPECT_EQ(r.status, 2);
  expect_one_error_line(r, {"s/run.h5.partial (a symbolic link)",
                            "s/trajectory.partial (a symbolic link)", "in the way of the run"});

  fs::create_directories(dir_ / "f");
  fs::create_directories(dir_ / "elsewhere");
  fs::create_directory_symlink(dir_ / "elsewhere", dir_ / "f" / "frames");
  r = gpf({"run", "short.toml", "--out", "f", "--quiet", "--set", "render.every=10", "--set",
           "render.width=64", "--set", "render.height=64"});
  EXPECT_EQ(r.status, 2);
  expect_one_error_line(r, {"f/frames (a symbolic link)"});
  EXPECT_TRUE(fs::is_empty(dir_ / "elsewhere"));

  // Planted in a run's own folder between a kill and the resume.
  killed_run("k");
  fs::remove(dir_ / "k" / "trajectory.partial");
  fs::create_symlink(dir_ / "target", dir_ / "k" / "trajectory.partial");
  r = gpf({"run", "--resume", "k", "--quiet"});
  EXPECT_EQ(r.status, 1);
  expect_one_error_line(r, {"k/trajectory.partial: it is a symbolic link"});
  EXPECT_EQ(read_text(dir_ / "target"), "precious");
  EXPECT_FALSE(fs::exists(dir_ / "k" / "run.h5"));
}

// Between a kill and the resume: a link planted at run.h5 is refused (a rename would replace
// it), a temporary the killed process left is removed by the resume.
TEST_F(Robustness, AResumeRefusesALinkAtRunH5AndRemovesTheKilledRunsTemporaries) {
  std::ofstream(dir_ / "target") << "precious";
  killed_run("k");
  fs::create_symlink(dir_ / "target", dir_ / "k" / "run.h5");
  Result r = gpf({"run", "--resume", "k", "--quiet"});
  EXPECT_EQ(r.status, 1);
  expect_one_error_line(r, {"k/run.h5: it is a symbolic link", "cannot be resumed"});
  EXPECT_TRUE(fs::is_symlink(dir_ / "k" / "run.h5"));
  EXPECT_EQ(read_text(dir_ / "target"), "precious");

  killed_run("f", {"--set", "run.sample=1500", "--set", "render.every=20", "--set",
                   "render.width=64", "--set", "render.height=64", "--set", "movie.enabled=true"});
  const auto pids = nlohmann::json::parse(read_text(dir_ / "f" / "gpf-manifest.json"))["pids"];
  ASSERT_EQ(pids.size(), 1u);
  const std::string dead = "frame_000000.png.tmp." + std::to_string(pids[0].get<long>()) + ".7";
  const std::string other = "frame_000000.png.tmp.1.7";  // not the run's process: not its own
  std::ofstream(dir_ / "f" / "frames" / dead) << "half";
  std::ofstream(dir_ / "f" / "frames" / other) << "mine";
  const std::vector<std::string> parts{"movie-parts/open_notes.mp4",
                                       "movie-parts/part_of_my_holiday.mp4.txt"};
  for (const auto& p : parts) std::ofstream(dir_ / "f" / p) << "mine";
  r = gpf({"run", "--resume", "f", "--quiet"}, 120);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir_ / "f" / "run.h5"));
  EXPECT_FALSE(fs::exists(dir_ / "f" / "frames" / dead));
  EXPECT_EQ(read_text(dir_ / "f" / "frames" / other), "mine");
  for (const auto& e : fs::directory_iterator(dir_ / "f" / "frames")) {
    const std::string name = e.path().filename().string();
    EXPECT_TRUE(name.ends_with(".png") || name == other) << name;
  }
  EXPECT_TRUE(fs::exists(dir_ / "f" / "movie.mp4"));
  for (const auto& p : parts) EXPECT_EQ(read_text(dir_ / "f" / p), "mine") << p;
}

// ---- 9: files gpf did not write ---------------------------------------------------------------

TEST_F(Robustness, FilesGpfDidNotWriteAreNeverDeleted) {
  const fs::path out = dir_ / "mine";
  const std::vector<std::string> mine{"movie.mp4", "frames/frame_000999.png",
                                      "movie-parts/part_000000_000001.mp4", "spacetime.png"};
  for (const auto& f : mine) {
    fs::create_directories((out / f).parent_path());
    std::ofstream(out / f) << "mine";
  }
  // A run that would write over them is refused, with --force too.
  for (const char* force : {"--quiet", "--force"}) {
    const Result r =
        gpf({"run", "short.toml", "--out", "mine", "--quiet", force, "--set", "render.every=10",
             "--set", "render.width=64", "--set", "render.height=64", "--set",
             "render.spacetime=true", "--set", "movie.enabled=true"});
    EXPECT_EQ(r.status, 2);
    expect_one_error_line(r, {"mine/frames/frame_000999.png", "mine/movie.mp4",
                              "in the way of the run", "neither removes nor writes over"});
  }
  for (const auto& f : mine) EXPECT_EQ(read_text(out / f), "mine") << f;
  // One that writes none of them leaves them as they are (they used to be deleted).
  EXPECT_EQ(gpf({"run", "short.toml", "--out", "mine", "--quiet"}).status, 0);
  for (const auto& f : mine) EXPECT_EQ(read_text(out / f), "mine") << f;
  EXPECT_TRUE(fs::exists(out / "run.h5"));

  // --force over another run removes the files it wrote, and nothing named like them: a frame
  // that is not frame_%06d.png, one beyond the run's last frame, names like its temporaries,
  // files in movie-parts/ that are not parts.
  const std::vector<std::string> render{
      "--set", "render.every=10",       "--set", "render.width=64",   "--set", "render.height=64",
      "--set", "render.spacetime=true", "--set", "movie.enabled=true"};
  const auto plant = [&](const fs::path& folder, const std::vector<std::string>& names) {
    for (const auto& f : names) {
      fs::create_directories((folder / f).parent_path());
      std::ofstream(folder / f) << "mine";
    }
  };
  std::vector<std::string> args{"run", "short.toml", "--out", "done", "--quiet"};
  args.insert(args.end(), render.begin(), render.end());
  ASSERT_EQ(gpf(args).status, 0);
  const fs::path done = dir_ / "done";
  ASSERT_TRUE(fs::exists(done / "frames" / "frame_000001.png"));
  ASSERT_FALSE(fs::exists(done / "frames" / "frame_000200.png"));
  const std::vector<std::string> foreign{"frames/frame_1.png",
                                         "frames/frame_000200.png",
                                         "frames/frame_001520.png",
                                         "frames/frame_000001.png.tmp.x.1",
                                         "run.h5.part",
                                         "summary.json.partial",
                                         "spacetime.png.part",
                                         ".run.h5.tmp.1.2",
                                         ".summary.json.tmp.1.2",
                                         "notes.txt"};
  plant(done, foreign);
  ASSERT_EQ(gpf({"run", "short.toml", "--out", "done", "--quiet", "--force"}).status, 0);
  for (const auto& f : foreign) EXPECT_EQ(read_text(done / f), "mine") << f;
  EXPECT_FALSE(fs::exists(done / "frames" / "frame_000001.png"));  // the old run's
  EXPECT_FALSE(fs::exists(done / "spacetime.png"));

  // The same in the folder of a killed run, whose movie parts are still there.
  killed_run("k", render);
  const std::vector<std::string> parts{"movie-parts/part_of_my_holiday.mp4.txt",
                                       "movie-parts/open_notes.mp4", "frames/frame_1.png"};
  plant(dir_ / "k", parts);
  ASSERT_EQ(gpf({"run", "short.toml", "--out", "k", "--quiet", "--force"}).status, 0);
  for (const auto& f : parts) EXPECT_EQ(read_text(dir_ / "k" / f), "mine") << f;
}

// gpf render keeps its folder as a run does: no link followed, nothing it did not write removed
// or written over, an earlier render replaced only with --force.
TEST_F(Robustness, RenderNeverFollowsALinkNorDeletesWhatItDidNotWrite) {
  ASSERT_EQ(gpf({"run", "short.toml", "--out", "r", "--quiet"}).status, 0);
  const fs::path r = dir_ / "r";
  const auto render = [&](std::vector<std::string> more) {
    std::vector<std::string> args{"render",
                                  "r",
                                  "--quiet",
                                  "--set",
                                  "render.width=64",
                                  "--set",
                                  "render.height=64",
                                  "--set",
                                  "render.spacetime=true"};
    args.insert(args.end(), more.begin(), more.end());
    return gpf(args);
  };
  fs::create_directories(dir_ / "elsewhere");
  std::ofstream(dir_ / "elsewhere" / "frame_000000.png") << "mine";
  fs::create_directories(r / "render");
  fs::create_directory_symlink(dir_ / "elsewhere", r / "render" / "frames");
  for (const char* force : {"--quiet", "--force"}) {
    const Result linked = render({force});
    EXPECT_EQ(linked.status, 2) << linked.err;
    expect_one_error_line(linked, {"r/render/frames (a symbolic link)"});
  }
  EXPECT_EQ(read_text(dir_ / "elsewhere" / "frame_000000.png"), "mine");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_ / "elsewhere"), fs::directory_iterator()), 1);

  fs::remove(r / "render" / "frames");
  const std::vector<std::string> mine{"render/frames/frame_999999.png", "render/movie.mp4",
                                      "render/spacetime.png"};
  for (const auto& f : mine) {
    fs::create_directories((r / f).parent_path());
    std::ofstream(r / f) << "mine";
  }
  for (const char* force : {"--quiet", "--force"}) {
    const Result theirs = render({"--movie", force});
    EXPECT_EQ(theirs.status, 2) << theirs.err;
    expect_one_error_line(theirs, {"r/render/movie.mp4", "in the way"});
  }
  for (const auto& f : mine) EXPECT_EQ(read_text(r / f), "mine") << f;

  // Its own earlier render is replaced with --force only; a folder refused is not created.
  ASSERT_EQ(render({"--movie", "--out", "again"}).status, 0);
  ASSERT_TRUE(fs::exists(dir_ / "again" / "frames" / "frame_000000.png"));
  const Result twice = render({"--out", "again"});
  EXPECT_EQ(twice.status, 2);
  expect_one_error_line(twice, {"again", "--force"});
  std::ofstream(dir_ / "again" / "frames" / "notes.txt") << "mine";
  EXPECT_EQ(render({"--out", "again", "--force"}).status, 0);
  EXPECT_FALSE(fs::exists(dir_ / "again" / "movie.mp4"));  // the earlier render's
  EXPECT_TRUE(fs::exists(dir_ / "again" / "frames" / "frame_000000.png"));
  EXPECT_EQ(read_text(dir_ / "again" / "frames" / "notes.txt"), "mine");
  for (const char* run : {"r", "other"}) {  // a run's folder, its own or another's
    if (std::string(run) == "other") {
      ASSERT_EQ(gpf({"run", "short.toml", "--out", "other", "--quiet"}).status, 0);
    }
    const Result into_run = render({"--out", run, "--force"});
    EXPECT_EQ(into_run.status, 2);
    expect_one_error_line(into_run, {std::string(run) + " holds a gpf run", "another --out"});
    EXPECT_TRUE(fs::exists(dir_ / run / "run.h5"));
  }
}

// The export is renamed into place: over a device node, a fifo or a link that would replace it,
// over an existing file without --force silently lose it.
TEST_F(Robustness, ExportReplacesOnlyARegularFileAndOnlyWithForce) {
  ASSERT_EQ(gpf({"run", "short.toml", "--out", "r", "--quiet"}).status, 0);
  const fs::path gsd = dir_ / "r.gsd";
  ASSERT_EQ(gpf({"export", "r", "--out", "r.gsd", "--quiet"}).status, 0);
  const std::string first = read_text(gsd);
  std::ofstream(gsd) << "mine";
  const Result again = gpf({"export", "r", "--out", "r.gsd", "--quiet"});
  EXPECT_EQ(again.status, 2);
  expect_one_error_line(again, {"r.gsd: exists", "--force"});
  EXPECT_EQ(read_text(gsd), "mine");
  EXPECT_EQ(gpf({"export", "r", "--out", "r.gsd", "--quiet", "--force"}).status, 0);
  EXPECT_EQ(read_text(gsd), first);

  ASSERT_EQ(::mkfifo((dir_ / "pipe.gsd").c_str(), 0644), 0);
  fs::create_symlink(dir_ / "target", dir_ / "link.gsd");
  std::vector<std::string> odd{"pipe.gsd", "link.gsd"};
  // A device node like /dev/full, made in the test's own folder (needs root).
  if (::geteuid() == 0 && ::mknod((dir_ / "full.gsd").c_str(), S_IFCHR | 0666, makedev(1, 7)) == 0)
    odd.push_back("full.gsd");
  for (const std::string& name : odd) {
    const Result r = gpf({"export", "r", "--out", name, "--quiet", "--force"});
    EXPECT_EQ(r.status, 2) << name;
    expect_one_error_line(r, {name + ": is ", "never replaces"});
  }
  EXPECT_TRUE(fs::is_fifo(dir_ / "pipe.gsd"));
  EXPECT_TRUE(fs::is_symlink(dir_ / "link.gsd"));
  EXPECT_FALSE(fs::exists(dir_ / "target"));
  if (odd.size() == 3) {
    EXPECT_TRUE(fs::is_character_file(dir_ / "full.gsd"));
  }
}

// ---- 4: a full disk while run.h5 is written -----------------------------------------------------

void expect_clean_write_failure(const Result& r, const fs::path& out, const std::string& why) {
  EXPECT_EQ(r.status, 1) << r.err;  // not a signal
  expect_one_error_line(r, {"run.h5.partial", why});
  EXPECT_FALSE(fs::exists(out / "run.h5"));
  EXPECT_FALSE(fs::exists(out / "run.h5.partial"));
  EXPECT_FALSE(fs::exists(out / "summary.json"));
}

// No file may grow beyond 100 kB (RLIMIT_FSIZE): run.h5 is the first that must, and its writes
// fail as they would on a full disk (EFBIG instead of ENOSPC). Needs no privileges.
TEST_F(Robustness, AFileSizeLimitWhileWritingRunH5IsOneErrorAndNoFile) {
  const Result r =
      gpf({"run", "short.toml", "--out", "full", "--quiet", "--set", "output.trajectory_every=0"},
          60, 100 << 10);
  expect_clean_write_failure(r, dir_ / "full", "File too large");
}

// With checkpoints on, the finished sampling is checkpointed before run.h5 is written: a disk
// that fills then (here a 600 kB file-size limit, above the ~260 kB checkpoint, below the ~1 MB
// run.h5) leaves the checkpoint, and --resume writes the results of the uninterrupted run.
TEST_F(Robustness, AFullDiskWhileWritingRunH5LeavesACheckpointToResume) {
  const std::vector<std::string> sets = {"--set", "output.trajectory_every=0", "--set",
                                         "output.checkpoint_every=300"};
  std::vector<std::string> args = {"run", "short.toml", "--out", "whole", "--quiet"};
  args.insert(args.end(), sets.begin(), sets.end());
  ASSERT_EQ(gpf(args).status, 0);
  args[3] = "full";
  const Result r = gpf(args, 60, 600 << 10);
  EXPECT_EQ(r.status, 1) << r.err;
  expect_one_error_line(r, {"run.h5.partial", "File too large"});
  EXPECT_FALSE(fs::exists(dir_ / "full" / "run.h5"));
  ASSERT_TRUE(fs::exists(dir_ / "full" / "checkpoint.gpf"));
  ASSERT_EQ(gpf({"run", "--resume", "full", "--quiet"}).status, 0);
  EXPECT_FALSE(fs::exists(dir_ / "full" / "checkpoint.gpf"));
  const auto a = gpf_test::read_json(dir_ / "whole" / "summary.json"),
             b = gpf_test::read_json(dir_ / "full" / "summary.json");
  for (const char* key : {"collisions", "time", "temperature", "momentum_balance"})
    EXPECT_EQ(a[key], b[key]) << key;
  const gpf::H5mdReader ra(dir_ / "whole" / "run.h5"), rb(dir_ / "full" / "run.h5");
  for (const char* path : {"profiles/Ux", "profiles/T", "profiles/nu"})
    EXPECT_TRUE(same_bits(ra.read(path).values, rb.read(path).values)) << path;
}

// The same on a real full file system: a 256 kB tmpfs (needs root and a kernel that lets it
// mount one; skipped otherwise).
TEST_F(Robustness, AFullDiskWhileWritingRunH5IsOneErrorAndNoFile) {
  const fs::path mnt = dir_ / "small";
  fs::create_directories(mnt);
  if (::geteuid() != 0 || ::mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=256k") != 0)
    GTEST_SKIP() << "cannot mount a tmpfs here: " << std::strerror(errno);
  const Result r = gpf({"run", "short.toml", "--out", "small/out", "--quiet", "--set",
                        "output.trajectory_every=0", "--set", "output.max_disk_gb=1"});
  expect_clean_write_failure(r, mnt / "out", "No space left on device");
  ::umount(mnt.c_str());
}

// ---- 5: scenes that never finish -----------------------------------------------------------

TEST_F(Robustness, InelasticCollapseWithoutTheTcModelStopsWithAnErrorNamingIt) {
  const std::string quickstart = GPF_SOURCE_DIR "/scenes/quickstart.toml";
  for (const char* e_n : {"0.01", "0.05"}) {
    const Result r =
        gpf({"run", quickstart, "--out", std::string("collapse-") + e_n, "--quiet", "--set",
             std::string("collisions.e_n=") + e_n, "--set", "collisions.tc=0"});
    EXPECT_EQ(r.status, 1) << e_n;
    expect_one_error_line(
        r, {"the run stalls in inelastic collapse", "collisions.tc = 0", "switch on the TC model"});
  }
}

TEST_F(Robustness, DilutePlasticCollisionsStopWithAnError) {
  const Result r = gpf({"run", GPF_SOURCE_DIR "/scenes/dilute-rough.toml", "--out", "dilute",
                        "--quiet", "--set", "collisions.e_n=1e-9"});
  EXPECT_EQ(r.status, 1);
  expect_one_error_line(
      r, {"the run stalls in inelastic collapse", "collisions.tc = 1e-05", "try a larger tc"});
}

TEST_F(Robustness, DisksThatStopCollidingEndTheRunWithAnError) {
  const std::string quickstart = GPF_SOURCE_DIR "/scenes/quickstart.toml";
  for (const std::vector<std::string>& system :
       {std::vector<std::string>{"system.particles=1", "system.width=2"},
        {"system.particles=2", "system.width=3"}}) {
    const Result r = gpf({"run", quickstart, "--out", "few-" + system[0], "--quiet", "--set",
                          system[0], "--set", system[1], "--set", "system.area_fraction=0.1"});
    EXPECT_EQ(r.status, 1) << system[0];
    expect_one_error_line(r, {"the run stalls: collisions have all but stopped",
                              "its collision target cannot be reached"});
  }
  const Result g =
      gpf({"run", quickstart, "--out", "g", "--quiet", "--set", "system.gravity=1e12"});
  EXPECT_EQ(g.status, 2);
  expect_one_error_line(g, {"system.gravity = 1e12", "allowed: gravity = 0 (none) or 1e-6"});
}

// A run ends at its collision target whatever its sampling interval: a healthy flow sampled
// rarely (intervals longer than the stall watch's window, from t = 0) is no stall, and an
// interval longer than the whole sampling is refused before sampling begins.
TEST_F(Robustness, RareSamplesAreNoStallAndAnIntervalBeyondTheRunIsRefused) {
  const std::string tiny = R"(name = "tiny"
[system]
particles = 60
width = 8
area_fraction = 0.3
[collisions]
e_n = 0.9
[run]
warmup = 0
sample = 1000
[stats]
bins = 4
)";
  std::ofstream(dir_ / "tiny.toml") << tiny;
  // About 4 samples in ~420 time units: each interval spans ~250 expected collisions per
  // particle, beyond the stall watch's window of 100.
  const Result rare =
      gpf({"run", "tiny.toml", "--out", "rare", "--quiet", "--set", "run.sample_every=100"});
  EXPECT_EQ(rare.status, 0) << rare.err;
  const auto summary = gpf_test::read_json(dir_ / "rare" / "summary.json");
  EXPECT_GE(summary["collisions_per_particle"].get<double>(), 1000);
  EXPECT_LT(summary["collisions_per_particle"].get<double>(), 1000.1);
  const Result never =
      gpf({"run", "tiny.toml", "--out", "never", "--quiet", "--set", "run.sample_every=1e6"});
  EXPECT_EQ(never.status, 1);
  expect_one_error_line(never, {"run.sample_every = 1e+06", "choose run.sample_every <="});
  EXPECT_FALSE(fs::exists(dir_ / "never" / "summary.json"));
}

// ---- 6, 7: bounds on output and memory ---------------------------------------------------------

TEST_F(Robustness, RunawayOutputAndMemoryAreRefusedBeforeTheRunWithTheEstimate) {
  Result r = gpf(
      {"run", "short.toml", "--out", "huge", "--quiet", "--set", "output.trajectory_every=1e-300"});
  EXPECT_EQ(r.status, 2);
  expect_one_error_line(
      r, {"the run would write about", "trajectory: ", "frames",
          "more than output.max_disk_gb = \"auto\" (the ", "output.trajectory_every"});
  EXPECT_FALSE(fs::exists(dir_ / "huge" / "trajectory.partial"));
  r = gpf({"run", "short.toml", "--out", "huge", "--quiet", "--set",
           "output.trajectory_every=0.001", "--set", "output.max_disk_gb=0.001"});
  EXPECT_EQ(r.status, 2);
  expect_one_error_line(r, {"more than output.max_disk_gb = 0.001"});

  const auto t0 = std::chrono::steady_clock::now();
  r = gpf({"run", "short.toml", "--out", "many", "--quiet", "--set", "system.particles=200000000"});
  EXPECT_EQ(r.status, 2);
  expect_one_error_line(r, {"the run needs about", "of memory for 200000000 disks",
                            "more than output.max_memory_gb = \"auto\" (80 % of the "});
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 20);
  r = gpf({"run", "short.toml", "--out", "many", "--quiet", "--set", "output.max_memory_gb=0.01"});
  EXPECT_EQ(r.status, 2);
  expect_one_error_line(r, {"more than output.max_memory_gb = 0.01"});
}

// A cooling gas collides ever more rarely: its time, and with it the frames it stores, grows far
// beyond the estimate made from its start; the bound on what it writes holds all the same.
// What scales with the scene's settings rather than its disks is in the estimate and checked
// before it is allocated; a refusal leaves no folder behind.
TEST_F(Robustness, SettingsThatNeedTooMuchMemoryAreRefusedBeforeAnythingIsAllocated) {
  // A channel of 7.85e8 d: 1000 disks at nu = 1e-6 in a width of 1.001 (no trajectory: its
  // disk bound would refuse the run first).
  const std::vector<std::string> long_channel{
      "--set", "system.particles=1000",     "--set", "system.width=1.001",
      "--set", "system.area_fraction=1e-6", "--set", "output.trajectory_every=0"};
  struct Case {
    std::vector<std::string> sets;
    std::vector<std::string> words;
  };
  const std::vector<Case> cases{
      {{"--set", "stats.pair_resolution=1e-6", "--set", "stats.bins=18"},
       {"the run needs about", "stats.pair_resolution = 1e-06", "output.max_memory_gb"}},
      {{"--set", "system.cell_size=1", "--set", "output.max_memory_gb=10"},
       {"the run needs about", "the cell grid (system.cell_size = 1)",
        "more than output.max_memory_gb = 10"}},
      {{"--set", "waves.enabled=true", "--set", "waves.column_width=0.1"},
       {"waves.column_width = 0.1", "more than 1e8", "use a larger waves.column_width"}},
      {{"--set", "render.every=1e-3", "--set", "render.frames=false", "--set", "movie.enabled=true",
        "--set", "render.spacetime=true", "--set", "render.spacetime_columns=10000", "--set",
        "run.sample=1e6", "--set", "output.max_disk_gb=1e6"},
       {"the run needs about", "the space-time diagram"}}};
  int k = 0;
  for (const Case& c : cases) {
    const std::string out = "big/" + std::to_string(k++) + "/out";
    std::vector<std::string> args{"run", "short.toml", "--out", out, "--quiet"};
    if (k == 2 || k == 3) args.insert(args.end(), long_channel.begin(), long_channel.end());
    args.insert(args.end(), c.sets.begin(), c.sets.end());
    const auto t0 = std::chrono::steady_clock::now();
    const Result r = gpf(args, 30);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(r.status, 2) << c.words[0] << "\n" << r.err;
    expect_one_error_line(r, c.words);
    EXPECT_LT(seconds, 10) << c.words[0];
    EXPECT_FALSE(fs::exists(dir_ / "big")) << c.words[0];  // no folder it created
  }
}

TEST_F(Robustness, ARunThatOutgrowsItsEstimateStopsAtTheDiskBound) {
  std::ofstream(dir_ / "cooling.toml") << R"(name = "cooling"
[system]
particles = 100
width = 11
area_fraction = 0.3
boundary_y = "periodic"
gravity = 0
[collisions]
e_n = 0.3
[run]
warmup = 0
sample = 20
[output]
trajectory_every = 0.05
checkpoint_every = 0
max_disk_gb = 0.002
)";
  const Result r = gpf({"run", "cooling.toml", "--out", "cool", "--quiet"});
  EXPECT_EQ(r.status, 1);
  expect_one_error_line(r, {"the run's output would exceed output.max_disk_gb (0.002 GB) with its "
                            "next frame"});
  EXPECT_LE(fs::file_size(dir_ / "cool" / "trajectory.partial"), 2e6);
}

// ---- 10: damaged results ----------------------------------------------------------------------

// The file offset of the first stored chunk of a dataset.
haddr_t chunk_address(const fs::path& file, const char* dataset) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t d = H5Dopen2(f, dataset, H5P_DEFAULT);
  const hid_t space = H5Dget_space(d);
  hsize_t offset[3] = {0, 0, 0}, size = 0;
  unsigned mask = 0;
  haddr_t address = HADDR_UNDEF;
  H5Dget_chunk_info(d, space, 0, offset, &mask, &address, &size);
  H5Sclose(space);
  H5Dclose(d);
  H5Fclose(f);
  return address;
}

void flip_byte(const fs::path& file, haddr_t at) {
  std::fstream io(file, std::ios::in | std::ios::out | std::ios::binary);
  io.seekg(std::streamoff(at));
  char c = 0;
  io.read(&c, 1);
  c = char(c ^ 0x10);
  io.seekp(std::streamoff(at));
  io.write(&c, 1);
}

// Writes values into a dataset the way another program would: its checksum is then right.
void overwrite(const fs::path& file, const char* dataset, hsize_t index, double value) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  const hid_t d = H5Dopen2(f, dataset, H5P_DEFAULT);
  const hid_t space = H5Dget_space(d);
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> start(std::size_t(rank), 0), count(std::size_t(rank), 1);
  start[rank - 1] = index;
  H5Sselect_hyperslab(space, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
  const hsize_t one = 1;
  const hid_t mem = H5Screate_simple(1, &one, nullptr);
  H5Dwrite(d, H5T_NATIVE_DOUBLE, mem, space, H5P_DEFAULT, &value);
  H5Sclose(mem);
  H5Sclose(space);
  H5Dclose(d);
  H5Fclose(f);
}

TEST_F(Robustness, DamagedResultsAreRefusedByRenderAndPlot) {
  ASSERT_EQ(
      gpf({"run", "short.toml", "--out", "good", "--quiet", "--set", "output.trajectory_every=0.5"})
          .status,
      0);
  const fs::path good = dir_ / "good" / "run.h5";
  for (const char* what : {"bad-frames", "bad-profile", "nan-frame", "big-profile", "nan-nu"}) {
    fs::create_directories(dir_ / what);
    fs::copy_file(good, dir_ / what / "run.h5");
  }

  // Bit flips in the data, where HDF5's structure is intact: the checksums catch them.
  flip_byte(dir_ / "bad-frames/run.h5",
            chunk_address(dir_ / "bad-frames/run.h5", "/particles/all/position/value") + 100);
  flip_byte(dir_ / "bad-profile/run.h5",
            chunk_address(dir_ / "bad-profile/run.h5", "/observables/profiles/Ux") + 20);
  Result r = gpf({"render", "bad-frames/run.h5", "--quiet", "--set", "render.width=64", "--set",
                  "render.height=64"});
  EXPECT_EQ(r.status, 1);
  expect_one_error_line(r, {"bad-frames/run.h5", "/particles/all/position/value",
                            "checksum does not match: the file is damaged"});
  r = gpf({"plot", "bad-profile/run.h5", "--what", "profiles"});
  EXPECT_EQ(r.status, 1);
  expect_one_error_line(r, {"bad-profile/run.h5", "profiles/Ux", "checksum does not match"});
  EXPECT_FALSE(fs::exists(dir_ / "bad-profile" / "plot-profiles.png"));

  // Values gpf never writes, written with a valid checksum.
  overwrite(dir_ / "nan-frame/run.h5", "/particles/all/position/value", 0, NAN);
  overwrite(dir_ / "big-profile/run.h5", "/observables/profiles/Ux", 2, 1e300);
  overwrite(dir_ / "nan-nu/run.h5", "/observables/profiles/nu", 3, NAN);
  r = gpf({"render", "nan-frame/run.h5", "--quiet", "--set", "render.width=64", "--set",
           "render.height=64"});
  EXPECT_EQ(r.status, 1);
  expect_one_error_line(r, {"/particles/all/position/value: frame 0 puts disk 0 at (nan",
                            "outside the", "the file is damaged"});
  r = gpf({"plot", "big-profile/run.h5", "--what", "profiles"});
  EXPECT_EQ(r.status, 1);
  expect_one_error_line(r, {"/observables/profiles/Ux holds 1e+300 at index 2", "damaged"});
  r = gpf({"plot", "nan-nu/run.h5", "--what", "profiles"});
  EXPECT_EQ(r.status, 1);
  expect_one_error_line(r, {"/observables/profiles/nu holds nan at index 3", "(allowed: 0 to 1)"});

  // The undamaged file draws.
  EXPECT_EQ(gpf({"plot", "good/run.h5", "--what", "profiles"}).status, 0);
}

// The byte offset of text in a file (npos if it is not there).
std::size_t find_in_file(const fs::path& file, const std::string& text) {
  return read_text(file).find(text);
}

// What h5py does to change a text of another length: the dataset is deleted and written anew.
void replace_scene(const fs::path& file, const std::string& from, const std::string& to) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  const hid_t d = H5Dopen2(f, "/parameters/scene", H5P_DEFAULT);
  const hid_t type = H5Dget_type(d);
  std::string text(H5Tget_size(type), '\0');
  H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, text.data());
  H5Tclose(type);
  H5Dclose(d);
  text = text.c_str();
  text.replace(text.find(from), from.size(), to);
  H5Ldelete(f, "/parameters/scene", H5P_DEFAULT);
  const hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, text.size() + 1);
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t n =
      H5Dcreate2(f, "/parameters/scene", t, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(n, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, text.c_str());
  H5Dclose(n);
  H5Sclose(space);
  H5Tclose(t);
  H5Fclose(f);
}

// A scalar written the way another program would (scalars have no chunk, so no checksum).
void overwrite_scalar(const fs::path& file, const char* dataset, double value) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  const hid_t d = H5Dopen2(f, dataset, H5P_DEFAULT);
  H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, &value);
  H5Dclose(d);
  H5Fclose(f);
}

// Damage no checksum of HDF5's sees: a scene, a scalar; and a damaged series behind a caption.
TEST_F(Robustness, EveryReaderRefusesAChangedSceneScalarOrSeries) {
  ASSERT_EQ(
      gpf({"run", "short.toml", "--out", "good", "--quiet", "--set", "collisions.e_n=0.9"}).status,
      0);
  const fs::path good = dir_ / "good" / "run.h5";
  for (const char* what : {"flipped-scene", "edited-scene", "scalar", "series"}) {
    fs::create_directories(dir_ / what);
    fs::copy_file(good, dir_ / what / "run.h5");
  }
  // A byte of the stored scene's text, found by searching the file for it.
  const std::size_t at = find_in_file(dir_ / "flipped-scene/run.h5", "# --set collisions.e_n=0.9");
  ASSERT_NE(at, std::string::npos);
  flip_byte(dir_ / "flipped-scene/run.h5", haddr_t(at + 25));  // 0.9 -> 0.)
  replace_scene(dir_ / "edited-scene/run.h5", "collisions.e_n=0.9", "collisions.e_n=0.1");
  overwrite_scalar(dir_ / "scalar/run.h5", "/observables/collision_rate", 1.0);
  flip_byte(
      dir_ / "series/run.h5",
      chunk_address(dir_ / "series/run.h5", "/observables/collisions_per_particle/value") + 12);

  const std::vector<std::string> draw{"--quiet", "--set", "render.width=64", "--set",
                                      "render.height=64"};
  const auto reader_commands = [&](const std::string& run) {
    std::vector<std::vector<std::string>> commands{
        {"render", run}, {"plot", run, "--what", "profiles"}, {"export", run, "--format", "gsd"}};
    commands[0].insert(commands[0].end(), draw.begin(), draw.end());
    return commands;
  };
  for (const char* what : {"flipped-scene", "edited-scene"})
    for (const auto& args : reader_commands(std::string(what) + "/run.h5")) {
      const Result r = gpf(args);
      EXPECT_EQ(r.status, 1) << what << " " << args[0];
      expect_one_error_line(r, {std::string(what) + "/run.h5", "/parameters/scene is damaged"});
    }
  std::vector<std::string> render{"render", "series/run.h5"};
  render.insert(render.end(), draw.begin(), draw.end());
  const Result r = gpf(render);
  EXPECT_EQ(r.status, 1);
  expect_one_error_line(r, {"series/run.h5", "collisions_per_particle", "checksum"});
  EXPECT_FALSE(fs::exists(dir_ / "series" / "render" / "frames" / "frame_000000.png"));
  // The scalar is read by whatever reads it: the reader itself refuses it.
  try {
    gpf::H5mdReader reader(dir_ / "scalar/run.h5");
    reader.read("collision_rate");
    ADD_FAILURE() << "a changed scalar was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/observables/collision_rate is damaged"),
              std::string::npos)
        << e.what();
  }
  EXPECT_NO_THROW(gpf::H5mdReader(good).read("collision_rate"));
  EXPECT_EQ(gpf(reader_commands("good/run.h5")[0]).status, 0);
}

TEST_F(Robustness, ProfilesOfARunOfFewBinsNeedNoBins) {
  ASSERT_EQ(gpf({"run", "short.toml", "--out", "few", "--quiet", "--set", "stats.bins=4"}).status,
            0);
  const Result r = gpf({"plot", "few", "--what", "profiles"});
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir_ / "few" / "plot-profiles.png"));
  const Result vdf = gpf({"plot", "few", "--what", "vdf"});  // the default 1,5,9 is theirs
  EXPECT_EQ(vdf.status, 2);
  expect_one_error_line(vdf, {"--bins: '5' is not a bin", "1..4"});
}

// ---- 12: the smaller input errors -----------------------------------------------------------

TEST_F(Robustness, EveryInputErrorExitsWithTwo) {
  for (const std::string& set :
       {std::string("system.gravity=1e-308"), std::string("system.area_fraction=5e-324"),
        std::string("name=-rf"), std::string("name=--out"), "name=" + std::string(300, 'n')}) {
    const Result r = gpf({"run", "short.toml", "--quiet", "--set", set});
    EXPECT_EQ(r.status, 2) << set;
    expect_one_error_line(r, {"short.toml: ", "(from --set)", "allowed: "});
  }
  // A fifo as the scene: refused at once, not waited on for a writer that never comes.
  ASSERT_EQ(::mkfifo((dir_ / "pipe.toml").c_str(), 0600), 0);
  const Result fifo = gpf({"run", "pipe.toml", "--quiet"}, 10);
  EXPECT_EQ(fifo.status, 2);
  expect_one_error_line(fifo, {"pipe.toml: is a fifo, not a scene file"});
  // A misspelt option: the closest one the command knows, or none when nothing is close.
  const Result typo = gpf({"run", "short.toml", "--quiet", "--sett", "x=1"});
  EXPECT_EQ(typo.status, 2);
  expect_one_error_line(typo, {"did you mean '--set' (for --sett)?"});
  const Result far = gpf({"run", "short.toml", "--quiet", "--zzzzzzzzzz"});
  EXPECT_EQ(far.status, 2);
  EXPECT_EQ(far.err.find("did you mean"), std::string::npos) << far.err;
  EXPECT_FALSE(fs::exists(dir_ / "renders"));
}

}  // namespace
