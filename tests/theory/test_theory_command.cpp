// gpf theory from the command line: what it writes, and one error line for what it cannot take.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

struct Outcome {
  int status = -1;
  std::string out, err;
};

Outcome gpf(const std::string& args, const fs::path& dir) {
  const fs::path err = dir / "stderr.txt";
  const std::string cmd = std::string(GPF_BINARY) + " " + args + " 2>" + err.string();
  Outcome o;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) return o;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, pipe)) > 0;) o.out.append(buf, n);
  const int raw = ::pclose(pipe);
  o.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  std::ifstream in(err);
  std::stringstream ss;
  ss << in.rdbuf();
  o.err = ss.str();
  return o;
}

class TheoryCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("gpf-theory-test-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string scene() const { return std::string(GPF_SOURCE_DIR) + "/scenes/quickstart.toml"; }
  fs::path dir_;
};

}  // namespace

TEST_F(TheoryCommand, WritesTheoryFileAndJson) {
  const Outcome o = gpf("theory " + scene() + " --out " + (dir_ / "t").string() + " --json " +
                            "--points 32 --stability --k 0.1:0.2:2",
                        dir_);
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_TRUE(fs::exists(dir_ / "t" / "theory.h5"));
  EXPECT_FALSE(fs::exists(dir_ / "t" / "theory.h5.partial"));
  const nlohmann::json j = nlohmann::json::parse(o.out);
  EXPECT_NEAR(j["mean_area_fraction"].get<double>(), 0.56, 1e-9);
  EXPECT_EQ(j["profiles"]["nu"].size(), 33u);
  EXPECT_EQ(j["bins"]["Ux"].size(), 18u);  // the scene's stats.bins
  ASSERT_EQ(j["stability"]["modes"].size(), 2u);
  EXPECT_DOUBLE_EQ(j["stability"]["modes"][1]["k"].get<double>(), 0.2);
  // Both walls carry the weight of the quickstart channel, rho_mean W g = 0.56 * 4/pi * 31, to
  // the truncation error of 32 points across a profile with g0's kink at nu = 0.69 (measured
  // 4.7e-6 relative, docs/theory.md#numerical-method).
  const double weight = 0.56 * 4 / M_PI * 31;
  EXPECT_NEAR(2 * j["wall_shear_stress"].get<double>(), weight, 1e-5 * weight);
}

TEST_F(TheoryCommand, RefusesFrictionlessWallsInOneLine) {
  const Outcome o = gpf(
      "theory " + scene() + " --out " + (dir_ / "t").string() + " --set collisions.beta_w=1", dir_);
  EXPECT_EQ(o.status, 2);
  EXPECT_EQ(o.err.rfind("gpf: error: ", 0), 0u) << o.err;
  EXPECT_NE(o.err.find("collisions.beta_w"), std::string::npos) << o.err;
  EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err;
  EXPECT_FALSE(fs::exists(dir_ / "t" / "theory.h5"));
}

TEST_F(TheoryCommand, RefusesABadWavenumberRange) {
  const Outcome o =
      gpf("theory " + scene() + " --out " + (dir_ / "t").string() + " --stability --k 1:x:3", dir_);
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("gpf: error: --k 1:x:3"), std::string::npos) << o.err;
}

// --compare sets a run's bin profiles beside the theory's: z is (theory - run) / error bin by
// bin, its counts follow from z, and a run of another channel is refused.
TEST_F(TheoryCommand, CompareGivesEachBinInUnitsOfTheRunsErrors) {
  const std::string run = (dir_ / "run").string();
  Outcome o = gpf(
      "run " + scene() + " --out " + run + " --quiet --set run.warmup=2000 --set run.sample=2000",
      dir_);
  ASSERT_EQ(o.status, 0) << o.err;
  o = gpf("theory " + scene() + " --out " + (dir_ / "t").string() +
              " --json --points 32 --compare " + run,
          dir_);
  ASSERT_EQ(o.status, 0) << o.err;
  const nlohmann::json c = nlohmann::json::parse(o.out)["compare"];
  for (const char* name : {"nu", "Ux", "T"}) {
    const auto& f = c[name];
    ASSERT_EQ(f["z"].size(), 18u) << name;
    int beyond = 0;
    for (std::size_t k = 0; k < 18; ++k) {
      const double z = f["z"][k].get<double>();
      const double expected = (f["theory"][k].get<double>() - f["run"][k].get<double>()) /
                              f["run_err"][k].get<double>();
      EXPECT_NEAR(z, expected, 1e-9 * std::max(1.0, std::fabs(z))) << name << " bin " << k;
      beyond += std::fabs(z) > 3;
    }
    EXPECT_EQ(f["bins_beyond_3_errors"].get<int>(), beyond) << name;
  }
  // The mass constraint holds in both: the bin means of nu average to the scene's 0.56 (the run's
  // bins hold all disks; the theory's integrate to the mean), so their means agree closely even
  // where single bins differ by many errors.
  double run_mean = 0, theory_mean = 0;
  for (std::size_t k = 0; k < 18; ++k)
    run_mean += c["nu"]["run"][k].get<double>() / 18,
        theory_mean += c["nu"]["theory"][k].get<double>() / 18;
  EXPECT_NEAR(theory_mean, 0.56, 1e-5);
  EXPECT_NEAR(run_mean, 0.56, 0.01);
  o = gpf("theory " + scene() + " --out " + (dir_ / "t").string() +
              " --set collisions.e_n=0.8 --compare " + run,
          dir_);
  EXPECT_EQ(o.status, 1);
  EXPECT_NE(o.err.find("is a run of another channel"), std::string::npos) << o.err;
}
