// The combination of replicas (src/run/replica_combine.*): the arithmetic on known numbers, and
// combine_replicas on small hand-written run folders, including what it refuses.
#include "run/replica_combine.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "h5md/h5md_file.hpp"
#include "h5md/h5md_reader.hpp"
#include "scene/scene.hpp"
#include "scene/schema.hpp"

namespace {

namespace fs = std::filesystem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

TEST(CombineValues, MeanStandardErrorSingleErrorAndChiSquareOfKnownNumbers) {
  // Element 0: 1, 2, 3 with errors 0.5: mean 2, sd 1, SE 1/sqrt(3), chi2 (1 + 0 + 1) / 0.25
  // over R - 1 = 2 degrees of freedom = 4. Element 1: 5, 5, 5: SE 0, chi2 0. Element 2 has a
  // NaN in one replica: not defined, and left out of the chi-square.
  const gpf::CombinedValues c = gpf::combine_values({{1, 5, kNaN}, {2, 5, 1}, {3, 5, 1}},
                                                    {{0.5, 1, 1}, {0.5, 1, 1}, {0.5, 1, 1}});
  EXPECT_DOUBLE_EQ(c.mean[0], 2);
  EXPECT_DOUBLE_EQ(c.err[0], 1 / std::sqrt(3.0));
  EXPECT_DOUBLE_EQ(c.err_single[0], 0.5);
  EXPECT_DOUBLE_EQ(c.mean[1], 5);
  EXPECT_DOUBLE_EQ(c.err[1], 0);
  EXPECT_TRUE(std::isnan(c.mean[2]) && std::isnan(c.err[2]) && std::isnan(c.err_single[2]));
  EXPECT_EQ(c.chi2_elements, 2u);
  EXPECT_DOUBLE_EQ(c.chi2, (4.0 + 0.0) / 2);
  // Without errors: mean and SE only.
  const gpf::CombinedValues plain = gpf::combine_values({{0}, {4}}, {});
  EXPECT_DOUBLE_EQ(plain.mean[0], 2);
  EXPECT_DOUBLE_EQ(plain.err[0], 2);  // sd = 2 sqrt(2), / sqrt(2)
  EXPECT_TRUE(plain.err_single.empty());
  EXPECT_TRUE(std::isnan(plain.chi2));
  EXPECT_THROW(gpf::combine_values({{1}}, {}), std::invalid_argument);
  EXPECT_THROW(gpf::combine_values({{1}, {1, 2}}, {}), std::invalid_argument);
}

const char* kScene = R"(name = "rep"
[system]
particles = 60
width = 9
area_fraction = 0.3
[run]
warmup = 50
sample = 300
)";

class Combine : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("gpf-test-combine-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  // A finished run folder seed=<seed> with a profile (and its errors), a histogram without
  // errors and a scalar, as run.h5 and summary.json hold them.
  fs::path replica(int seed, double shift, const std::string& commit = "0123456789ab",
                   const std::string& extra = "") {
    const fs::path d = dir_ / ("seed=" + std::to_string(seed));
    fs::create_directories(d);
    const gpf::Scene scene = gpf::parse_scene(
        kScene, "rep.toml",
        extra.empty() ? std::vector<std::string>{"system.seed=" + std::to_string(seed)}
                      : std::vector<std::string>{"system.seed=" + std::to_string(seed), extra});
    gpf::H5mdHeader header;
    header.author = "test";
    header.creator_version = "test";
    header.scales = {9, 3, 9, true};
    header.length = 20;
    header.width = 9;
    gpf::H5mdWriter w(d / "run.h5", header);
    w.write({{"profiles/Ux", {2}, {1 + shift, 2 - shift}, "d tau-1", "U_x"},
             {"profiles/Ux_err", {2}, {0.1, 0.2}, "d tau-1", "its error"},
             {"vdf/ux", {2, 2}, {shift, 1, 2, 3 * shift}, "1", "histogram"},
             {"pressure_Z", {}, {2 + shift}, "1", "Z"},
             {"pressure_Z_err", {}, {0.05}, "1", "its error"},
             {"pressure_Z_err_inefficiency", {}, {10 + 10 * shift}, "1", "inefficiency"}});
    w.write_parameters(kScene, "test", std::uint64_t(seed), "test", commit);
    w.close();
    nlohmann::ordered_json s = {{"schema_version", 2},
                                {"seed", seed},
                                {"pressure_Z", 2 + shift},
                                {"pressure_Z_err", 0.05},
                                {"units", {{"pressure_Z", "1"}}},
                                {"scene", gpf::schema::scene_json(scene)}};
    std::ofstream(d / "summary.json") << s.dump(2);
    return d;
  }

  fs::path dir_;
};

TEST_F(Combine, WritesTheReplicaMeanAndErrorsThatAReaderReadsBack) {
  const gpf::ReplicaSet set{dir_, {replica(1, 0), replica(2, 0.3), replica(3, 0.6)}};
  EXPECT_TRUE(gpf::combined_outdated(set));
  gpf::combine_replicas(set, "test combine");
  EXPECT_FALSE(gpf::combined_outdated(set));
  const gpf::H5mdReader r(dir_ / "combined.h5");
  // Shifts 0, 0.3, 0.6: mean shift 0.3, sd 0.3, SE 0.3 / sqrt(3).
  const double se = 0.3 / std::sqrt(3.0);
  const std::vector<double> ux = r.read("profiles/Ux").values,
                            ux_err = r.read("profiles/Ux_err").values;
  EXPECT_NEAR(ux[0], 1.3, 1e-14);
  EXPECT_NEAR(ux[1], 1.7, 1e-14);
  EXPECT_NEAR(ux_err[0], se, 1e-14);
  EXPECT_NEAR(r.read("profiles/Ux_err_single").values[1], 0.2, 1e-15);
  // chi2: element 0: (0.3^2 + 0 + 0.3^2) / 0.1^2 = 18, element 1: the same over 0.2^2 = 4.5;
  // over (R - 1) * 2 = 4 degrees of freedom.
  EXPECT_NEAR(r.read("profiles/Ux_replica_chi2").values[0], (18 + 4.5) / 4, 1e-12);
  const std::vector<double> h = r.read("vdf/ux").values, h_err = r.read("vdf/ux_err").values;
  EXPECT_NEAR(h[3], 0.9, 1e-14);
  EXPECT_NEAR(h_err[3], 0.9 / std::sqrt(3.0), 1e-14);
  EXPECT_NEAR(h_err[1], 0, 1e-15);
  EXPECT_EQ(r.read("profiles/Ux").unit, "d tau-1");
  // Twins are combined with their dataset, never as results of their own.
  EXPECT_NEAR(r.read("pressure_Z_err_single_inefficiency").values[0], 13, 1e-12);
  const std::vector<std::string> names = r.observables();
  EXPECT_EQ(std::count(names.begin(), names.end(), "pressure_Z_err_inefficiency_err"), 0);
  EXPECT_EQ(std::count(names.begin(), names.end(), "profiles/Ux_err_err"), 0);
  const auto a = r.read_attributes("replicas");
  EXPECT_EQ(std::get<std::int64_t>(a.at("count")), 3);
  EXPECT_EQ(std::get<std::string>(a.at("seeds")), "1 2 3");
  EXPECT_EQ(std::get<std::string>(a.at("version")), "test");
  EXPECT_EQ(std::get<std::string>(a.at("commit")), "0123456789ab");

  std::ifstream in(dir_ / "combined.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_NEAR(j["pressure_Z"]["mean"].get<double>(), 2.3, 1e-14);
  EXPECT_NEAR(j["pressure_Z"]["err"].get<double>(), se, 1e-14);
  EXPECT_NEAR(j["pressure_Z"]["err_single"].get<double>(), 0.05, 1e-15);
  EXPECT_EQ(j["units"]["pressure_Z"], "1");
  EXPECT_FALSE(j.contains("seed"));
}

TEST_F(Combine, RefusesOtherScenesOtherBuildsUnfinishedRunsAndOneSeedTwice) {
  const fs::path a = replica(1, 0), b = replica(2, 0.1, "0123456789ab", "run.sample=400");
  const auto message = [&](const std::vector<fs::path>& folders) -> std::string {
    try {
      gpf::combine_replicas({dir_, folders}, "test");
    } catch (const gpf::ReplicaError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message({a, b}).find("run.sample"), std::string::npos) << message({a, b});
  const fs::path c = replica(3, 0.1, "0123456789ab-dirty");
  EXPECT_NE(message({a, c}).find("different gpf builds"), std::string::npos) << message({a, c});
  EXPECT_NE(message({a, a}).find("twice"), std::string::npos);
  const fs::path d = replica(4, 0.2);
  std::ofstream(d / "checkpoint.gpf") << "x";
  EXPECT_NE(message({a, d}).find("not a finished run"), std::string::npos) << message({a, d});
  EXPECT_FALSE(fs::exists(dir_ / "combined.h5"));
}

}  // namespace
