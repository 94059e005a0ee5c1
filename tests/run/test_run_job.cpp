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

// What a run records, and how often, never changes what it simulates: every combination of
// trajectory frames, rendered frames, the wave field, sampling intervals and checkpoints at
// every pause ends in the same state at the same time after the same collisions, bit for bit.
TEST(RunJob, RecordingNeverChangesThePhysics) {
  const std::string base = R"(name = "recording"
[system]
particles = 300
area_fraction = 0.4
seed = 5
[run]
warmup = 150
sample = 200
)";
  const std::vector<std::pair<std::string, std::vector<std::string>>> variants = {
      {"nothing", {"output.checkpoint_every=0"}},
      {"trajectory", {"output.trajectory_every=0.5", "output.checkpoint_every=0"}},
      {"dense", {"output.trajectory_every=0.013", "run.sample_every=0.07"}},
      {"sparse", {"run.sample_every=3.1", "output.checkpoint_every=1e-9"}},
      {"waves", {"waves.enabled=true", "run.sample_every=0.2", "output.checkpoint_every=0"}},
      {"frames",
       {"render.every=0.4", "render.width=64", "render.height=36", "movie.enabled=false",
        "output.checkpoint_every=0"}},
  };
  Progress quiet(false);
  struct End {
    Snapshot state;
    Counters counters;
    double time;
  };
  std::vector<End> ends;
  for (const auto& [name, sets] : variants) {
    const auto dir = fresh_dir() / name;
    std::filesystem::create_directories(dir);
    RunJob job(parse_scene(base, "recording.toml", sets), dir, "test");
    job.run(quiet, true);
    End e;
    job.simulation().snapshot(e.state);
    e.counters = job.simulation().counters();
    e.time = job.simulation().time();
    ends.push_back(std::move(e));
  }
  for (std::size_t k = 1; k < ends.size(); ++k) {
    const End &a = ends[0], &b = ends[k];
    const std::string& name = variants[k].first;
    EXPECT_EQ(a.time, b.time) << name;
    EXPECT_EQ(a.counters.pair_collisions, b.counters.pair_collisions) << name;
    EXPECT_EQ(a.counters.wall_collisions, b.counters.wall_collisions) << name;
    EXPECT_EQ(a.counters.cell_crossings, b.counters.cell_crossings) << name;
    EXPECT_TRUE(same_bits(a.state.x, b.state.x) && same_bits(a.state.y, b.state.y) &&
                same_bits(a.state.vx, b.state.vx) && same_bits(a.state.vy, b.state.vy))
        << name;
  }
  // The run ended at its target, not at a sample: 350 collisions per particle, to one pair.
  const double cpp =
      (2.0 * double(ends[0].counters.pair_collisions) + double(ends[0].counters.wall_collisions)) /
      300;
  EXPECT_GE(cpp, 350);
  EXPECT_LE(cpp, 350 + 2.0 / 300);
}

}  // namespace
}  // namespace gpf
