// The run protocol driven directly, without the gpf binary: phases, checkpoints, resume.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "engine/simulation.hpp"
#include "h5md/h5md_reader.hpp"
#include "run/progress.hpp"
#include "run/run_job.hpp"
#include "scene/scene.hpp"

namespace gpf {
namespace {

std::filesystem::path fresh_dir() {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("gpf-run-job-" + std::to_string(::getpid()) + "-" +
                    ::testing::UnitTest::GetInstance()->current_test_info()->name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// The paper's dense channel, short: a few seconds of engine time at most.
Scene small_scene() {
  return parse_scene(R"(name = "protocol"
[system]
particles = 300
area_fraction = 0.4
seed = 5
[run]
warmup = 200
sample = 300
[output]
trajectory_every = 0.5
checkpoint_every = 0
)",
                     "protocol.toml");
}

std::vector<double> results_of(const std::filesystem::path& run_h5, const std::string& path) {
  return H5mdReader(run_h5).read(path).values;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

TEST(RunJob, PhasesAdvanceAndFinishWritesTheFiles) {
  const auto dir = fresh_dir();
  RunJob job(small_scene(), dir, "test");
  Progress quiet(false);
  EXPECT_EQ(job.clock().phase, 0);
  job.warm_up(quiet);
  EXPECT_EQ(job.clock().phase, 1);
  EXPECT_GE(job.simulation().collisions_per_particle(), 200);
  job.sample(quiet);
  EXPECT_EQ(job.clock().phase, 2);
  EXPECT_GT(job.clock().samples, 10u);
  job.finish(true);
  EXPECT_TRUE(std::filesystem::exists(dir / "run.h5"));
  EXPECT_TRUE(std::filesystem::exists(dir / "summary.json"));
  EXPECT_FALSE(std::filesystem::exists(dir / "trajectory.partial"));
  const auto summary = nlohmann::json::parse(std::ifstream(dir / "summary.json"));
  EXPECT_EQ(summary["scene"]["system"]["particles"], 300);
  EXPECT_EQ(H5mdReader(dir / "run.h5").frames(), job.clock().frames);
}

// A checkpoint taken mid-sampling, the job destroyed and resumed from it, gives the same bits as
// the run that went through.
TEST(RunJob, ResumedFromACheckpointItMatchesTheUninterruptedRun) {
  const auto straight = fresh_dir() / "straight";
  const auto resumed = straight.parent_path() / "resumed";
  std::filesystem::create_directories(straight);
  std::filesystem::create_directories(resumed);
  Progress quiet(false);
  {
    RunJob job(small_scene(), straight, "test");
    job.run(quiet, true);
  }
  {
    RunJob job(small_scene(), resumed, "test");
    job.warm_up(quiet);
    job.save_checkpoint();
  }
  ASSERT_TRUE(std::filesystem::exists(resumed / "checkpoint.gpf"));
  RunJob::resume(resumed)->run(quiet, true);
  EXPECT_FALSE(std::filesystem::exists(resumed / "checkpoint.gpf"));
  for (const char* path : {"profiles/Ux", "profiles/T", "profiles/nu"})
    EXPECT_TRUE(
        same_bits(results_of(straight / "run.h5", path), results_of(resumed / "run.h5", path)))
        << path;
  Snapshot a, b;
  const H5mdReader ra(straight / "run.h5"), rb(resumed / "run.h5");
  ASSERT_EQ(ra.frames(), rb.frames());
  ra.read_frame(ra.frames() - 1, a);
  rb.read_frame(rb.frames() - 1, b);
  EXPECT_TRUE(same_bits(a.x, b.x));
  EXPECT_TRUE(same_bits(a.vx, b.vx));
}

}  // namespace
}  // namespace gpf
