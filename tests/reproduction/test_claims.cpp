// The reduced reproduction of Vijayakumar & Alam (2007) that CI can afford: the bundled figure
// scenes at one point each, cut to a few thousand collisions per particle (the paper samples
// 3e5), checked for the qualitative claims that already hold at such short statistics. The full
// reproduction with error bars is scripts/reproduce.sh -> docs/reproduction.md.
//
// Each run takes a few seconds. The thresholds sit between what the claim predicts and what its
// negation would give, with the margins taken from the measured values noted at each check.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "cli_test_support.hpp"
#include "h5md/h5md_reader.hpp"

namespace {

namespace fs = std::filesystem;

class Claims : public ::testing::Test {
 protected:
  void SetUp() override { scratch_ = gpf_test::fresh_test_dir("gpf-claims"); }
  void TearDown() override { fs::remove_all(scratch_); }

  // Runs a bundled scene with overrides into scratch/run and opens its run.h5 (one replica: the
  // figure scenes ask gpf sweep for four).
  gpf::H5mdReader run(const std::string& scene, const std::string& sets) {
    const auto out = scratch_ / "run";
    const auto outcome =
        gpf_test::run_gpf(GPF_SOURCE_DIR, scratch_,
                          "run scenes/" + scene + " --quiet --set run.replicas=1 --out '" +
                              out.string() + "' " + sets);
    EXPECT_EQ(outcome.status, 0) << outcome.err;
    return gpf::H5mdReader(out / "run.h5");
  }

  fs::path scratch_;
};

std::vector<double> values(const gpf::H5mdReader& h5, const std::string& path) {
  return h5.read(path).values;
}

// Centre of the u/sigma histogram bin where row `bin` (0-based) of vdf/ux peaks, after a
// five-bin moving average that keeps single-bin counting noise from moving the peak.
double smoothed_mode(const gpf::H5mdReader& h5, int bin) {
  const auto histogram = h5.read("vdf/ux");
  const auto edges = values(h5, "vdf/edges_u");
  const std::size_t columns = histogram.shape.at(1);
  const double* row = histogram.values.data() + bin * columns;
  std::size_t best = 0;
  double best_value = -1;
  for (std::size_t k = 2; k + 2 < columns; ++k) {
    const double mean = (row[k - 2] + row[k - 1] + row[k] + row[k + 1] + row[k + 2]) / 5;
    if (mean > best_value) best_value = mean, best = k;
  }
  return (edges[best] + edges[best + 1]) / 2;
}

// Figure 1: smooth walls, e_n = 0.99: P(u_x) and P(u_y) Gaussian in every bin. At the centre
// of a nu = 0.3 channel after 5e3 collisions per particle, |excess kurtosis| and |skewness| come
// out at 0.01-0.04 (errors ~0.015); the over-populated tails of the dissipative plug (test
// below) have excess kurtosis 1-6. 0.15 leaves room for the short statistics only.
TEST_F(Claims, QuasiElasticSmoothWallCentreIsGaussian) {
  const auto h5 = run("fig1-smooth.toml",
                      "--set system.area_fraction=0.3 --set run.warmup=3e3 --set run.sample=5e3");
  const auto kurt_x = values(h5, "gaussianity/excess_kurtosis_x");
  const auto kurt_y = values(h5, "gaussianity/excess_kurtosis_y");
  const auto skew_x = values(h5, "profiles/skew_ux");
  const auto skew_y = values(h5, "profiles/skew_uy");
  for (const int bin : {8, 9}) {  // the paper's bins 9 and 10
    EXPECT_LT(std::abs(kurt_x[bin]), 0.15) << "bin " << bin + 1;
    EXPECT_LT(std::abs(kurt_y[bin]), 0.15) << "bin " << bin + 1;
    EXPECT_LT(std::abs(skew_x[bin]), 0.15) << "bin " << bin + 1;
    EXPECT_LT(std::abs(skew_y[bin]), 0.15) << "bin " << bin + 1;
  }
}

// Figures 2-3: nu = 0.56, e_n = 0.8: a plug forms at the centre, denser than the shear layers at
// the walls. Measured after 3e3 + 3e3 collisions per particle: nu = 0.89 in bins 9-10 against
// 0.23 in bins 1 and 18; a uniform channel would have 0.56 everywhere (somewhat less in the
// wall bins, which the disks' centres cannot fill). Asking for a centre above 0.75 and 2x the
// wall bins fails for anything short of a plug.
TEST_F(Claims, DissipativeDenseChannelFormsADenseCentre) {
  const auto h5 = run("fig2-3-dissipation.toml",
                      "--set collisions.e_n=0.8 --set run.warmup=3e3 --set run.sample=3e3");
  const auto nu = values(h5, "profiles/nu");
  const double centre = (nu[8] + nu[9]) / 2, walls = (nu[0] + nu[17]) / 2;
  EXPECT_GT(centre, 0.75);
  EXPECT_GT(centre, 2 * walls);
  // The paper's bin 5 (between the wall and the plug) skews towards negative u_x; measured
  // -1.06 here, errors ~0.05.
  EXPECT_LT(values(h5, "profiles/skew_ux")[4], -0.3);
}

// Figure 4: rough walls (beta_w = 0.1), e_n = 0.99, nu = 0.015: P(u_x) in bin 1 is asymmetric
// with its peak at negative u_x. Measured after 1e3 + 3e3 collisions per particle: the peak at
// -0.59 sigma (three histogram bins of 0.2 sigma below 0), skewness +1.09 +- 0.013.
TEST_F(Claims, RoughWallBinOnePeaksAtNegativeUx) {
  const auto h5 = run("fig4-rough.toml",
                      "--set system.area_fraction=0.015 --set run.warmup=1e3 --set run.sample=3e3");
  EXPECT_LT(smoothed_mode(h5, 0), -0.3);
  EXPECT_LT(smoothed_mode(h5, 17), -0.3);
  EXPECT_GT(values(h5, "profiles/skew_ux")[0], 0.5);
}

// Figure 4, lower inset: at nu = 0.015 the asymmetry fades as the walls get smoother, and at
// beta_w = 0.9 bin 1 is Gaussian: measured skewness -0.05 +- 0.01 and peak at 0, against +1.09
// and -0.59 sigma at beta_w = 0.1 (above).
TEST_F(Claims, SmoothWallBinOneIsSymmetricWhenDilute) {
  const auto h5 = run("fig4-roughness.toml",
                      "--set collisions.beta_w=0.9 --set run.warmup=1e3 --set run.sample=3e3");
  EXPECT_LT(std::abs(values(h5, "profiles/skew_ux")[0]), 0.2);
  EXPECT_LE(std::abs(smoothed_mode(h5, 0)), 0.21);  // the centre bin or one of its neighbours
}

}  // namespace

// docs/reproduction/claims.json is what the report's verdicts follow: every claim names what
// the paper says, what gpf measures and the criterion, with the date it took its form and the
// list of its earlier forms, and no claim is there twice.
TEST(ClaimsFile, EveryClaimHasItsCriterionDateAndHistory) {
  std::ifstream in(fs::path(GPF_SOURCE_DIR) / "docs" / "reproduction" / "claims.json");
  ASSERT_TRUE(in) << "docs/reproduction/claims.json is missing";
  const nlohmann::json claims = nlohmann::json::parse(in);
  ASSERT_TRUE(claims.at("claims").is_array());
  EXPECT_GE(claims["claims"].size(), 19u);  // the paper's claims the report covers
  std::set<std::string> ids;
  for (const nlohmann::json& c : claims["claims"]) {
    const std::string id = c.value("id", "");
    EXPECT_TRUE(ids.insert(id).second) << "claim " << id << " is there twice";
    for (const char* field : {"paper", "points", "observable", "criterion", "direction"})
      EXPECT_FALSE(c.value(field, std::string()).empty()) << id << " has no " << field;
    const std::string written = c.value("written", "");
    EXPECT_EQ(written.size(), 10u) << id << ": written must be a date, YYYY-MM-DD";
    ASSERT_TRUE(c.contains("history") && c["history"].is_array()) << id;
    for (const nlohmann::json& h : c["history"])
      for (const char* field : {"date", "reason", "criterion"})
        EXPECT_TRUE(h.contains(field)) << id << ": a history entry without " << field;
  }
}
