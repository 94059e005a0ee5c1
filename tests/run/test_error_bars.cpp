// The quoted errors against the scatter of independent seeds: a run's error bars mean what they
// say only if runs that differ in the seed alone scatter by about that much.
#include <gtest/gtest.h>
#include <unistd.h>

#include <fmt/format.h>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "h5md/h5md_reader.hpp"
#include "run/progress.hpp"
#include "run/run_job.hpp"
#include "scene/scene.hpp"

namespace gpf {
namespace {

constexpr int kSeeds = 8;

// A narrow channel with gravity, steady after its warm-up (momentum balance within 0.2 % of 1)
// and sampled 1200 times, so that the blocking analysis has all its levels: one to two seconds
// of engine time per seed.
Scene seeded_scene(int seed) {
  return parse_scene(fmt::format(R"(name = "seeds"
[system]
particles = 300
area_fraction = 0.3
width = 10
seed = {}
[collisions]
e_n = 0.8
[run]
warmup = 3000
sample = 3000
[stats]
bins = 6
[output]
checkpoint_every = 0
)",
                                 seed),
                     "seeds.toml");
}

TEST(Errors, IndependentSeedsScatterAsTheQuotedErrorsSay) {
  const auto root =
      std::filesystem::temp_directory_path() / ("gpf-errors-" + std::to_string(::getpid()));
  std::filesystem::remove_all(root);
  const std::vector<std::string> names = {"profiles/Ux", "profiles/T", "profiles/nu",
                                          "profiles/Txx", "profiles/Tyy"};
  // values[name][seed][bin], the quoted errors and their lower-bound marks alike
  std::vector<std::vector<std::vector<double>>> values(names.size()), errors(names.size()),
      bounds(names.size());
  Progress quiet(false);
  for (int seed = 1; seed <= kSeeds; ++seed) {
    const auto dir = root / std::to_string(seed);
    std::filesystem::create_directories(dir);
    RunJob job(seeded_scene(seed), dir, "test");
    job.run(quiet, true);
    const auto summary = nlohmann::json::parse(std::ifstream(dir / "summary.json"));
    EXPECT_EQ(summary["balances_steady"], true) << summary["balances_note"];
    H5mdReader r(dir / "run.h5");
    for (std::size_t k = 0; k < names.size(); ++k) {
      values[k].push_back(r.read(names[k]).values);
      errors[k].push_back(r.read(names[k] + "_err").values);
      bounds[k].push_back(r.read(names[k] + "_err_lower_bound").values);
    }
  }
  // Per observable and bin, over the seeds whose error is final (a plateau was found; at least
  // 5 of them): the scatter over seeds against the mean quoted variance, a reduced chi-square
  // with 4 to 7 degrees of freedom (mean 1, standard deviation 0.53 to 0.71 each). Their mean
  // over the 15-25 such cells of this scene has a standard deviation of about 0.15 if they were
  // independent, more since bins and observables share the flow: [0.6, 1.8] is more than two of
  // those on either side. Errors too small by a factor 1.5 give 2.25. (U_x's errors here are
  // lower bounds in every seed, and its reduced chi-square about 2: they take no part.)
  double sum = 0;
  int count = 0, lower_bounds = 0;
  for (std::size_t k = 0; k < names.size(); ++k) {
    const std::size_t bins = values[k][0].size();
    for (std::size_t b = 0; b < bins; ++b) {
      std::vector<int> final_seeds;
      for (int s = 0; s < kSeeds; ++s)
        if (bounds[k][s][b] == 0) final_seeds.push_back(s);
      lower_bounds += kSeeds - int(final_seeds.size());
      const int n = int(final_seeds.size());
      if (n < 5) continue;
      double mean = 0, quoted = 0, scatter = 0;
      for (int s : final_seeds) mean += values[k][s][b] / n;
      for (int s : final_seeds) {
        scatter += (values[k][s][b] - mean) * (values[k][s][b] - mean);
        quoted += errors[k][s][b] * errors[k][s][b] / n;
      }
      const double reduced = scatter / (n - 1) / quoted;
      ASSERT_TRUE(std::isfinite(reduced)) << names[k] << " bin " << b;
      sum += reduced;
      ++count;
      RecordProperty(fmt::format("{}_bin{}", names[k], b), fmt::format("{:.3f}", reduced));
    }
  }
  RecordProperty("lower_bounds", lower_bounds);
  ASSERT_GE(count, 10) << "too few final errors to judge; lower bounds: " << lower_bounds;
  const double mean_reduced = sum / count;
  EXPECT_GT(mean_reduced, 0.6);
  EXPECT_LT(mean_reduced, 1.8);
  if (!::testing::Test::HasFailure()) std::filesystem::remove_all(root);
}

// Stopped long before its flow is developed, a channel's walls do not yet carry its weight: the
// run says so in summary.json (momentum balance 0.93 here, 7 % from 1).
TEST(Errors, AnUnsteadyRunIsMarkedInItsSummary) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("gpf-unsteady-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const Scene scene = parse_scene(R"(name = "unsteady"
[system]
particles = 300
area_fraction = 0.4
seed = 1
[collisions]
e_n = 0.9
[run]
warmup = 1000
sample = 2000
[output]
checkpoint_every = 0
)",
                                  "unsteady.toml");
  Progress quiet(false);
  RunJob(scene, dir, "test").run(quiet, true);
  const auto summary = nlohmann::json::parse(std::ifstream(dir / "summary.json"));
  EXPECT_EQ(summary["balances_steady"], false);
  EXPECT_NE(summary["balances_note"].get<std::string>().find("momentum_balance"),
            std::string::npos);
  EXPECT_GT(std::abs(summary["momentum_balance"].get<double>() - 1), 0.05);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace gpf
