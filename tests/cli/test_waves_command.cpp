// gpf waves end to end on a tiny run with the density-wave field: each band's class in the text
// and in --json, the phase speed only where the class is travelling waves (else why not), every
// number with its unit, and the counts it comes from.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "cli_test_support.hpp"

namespace {

using gpf_test::Outcome;
using nlohmann::json;

class WavesCommand : public gpf_test::ScratchTest {
 protected:
  WavesCommand() : ScratchTest("gpf-test-waves") {}
  void SetUp() override {
    ScratchTest::SetUp();
    std::ofstream(dir_ / "waves.toml")
        << "name = \"tiny\"\n[system]\nparticles = 60\nwidth = 9\narea_fraction = 0.3\n"
           "[run]\nwarmup = 50\nsample = 300\n[stats]\nbins = 9\n[waves]\nenabled = true\n"
           "bands = [[4, 6]]\n";
    ASSERT_EQ(gpf("run waves.toml --out run --quiet").status, 0);
  }
};

// Every number lies under an object that names its unit (counts aside).
void expect_units(const json& j, const std::string& path, bool unit = false) {
  if (j.is_object()) {
    for (const auto& [key, value] : j.items())
      if (key != "counts" && key != "bins")
        expect_units(value, path + "." + key, unit || j.contains("unit"));
  } else if (j.is_array()) {
    for (const auto& v : j) expect_units(v, path + "[]", unit);
  } else if (j.is_number()) {
    EXPECT_TRUE(unit) << path;
  }
}

TEST_F(WavesCommand, EveryBandHasAClassAndThePhaseSpeedOnlyForTravellingWaves) {
  const Outcome o = gpf("waves run --json");
  ASSERT_EQ(o.status, 0) << o.err;
  const json j = json::parse(o.out);
  ASSERT_EQ(j["bands"].size(), 2u);
  const std::set<std::string> classes = {"none", "weak", "structure", "travelling waves"};
  for (const json& band : j["bands"]) {
    const std::string cls = band["class"];
    EXPECT_TRUE(classes.count(cls)) << cls;
    EXPECT_FALSE(band["class_reason"].get<std::string>().empty());
    EXPECT_TRUE(band["slugs"].is_boolean());
    EXPECT_EQ(band["phase_speed"].is_null(), cls != "travelling waves");
    if (cls != "travelling waves") {
      EXPECT_NE(band["phase_speed_why_not"].get<std::string>().find(cls), std::string::npos);
    }
    EXPECT_EQ(band["mean_flow"]["unit"], "d tau-1");
    EXPECT_TRUE(band["mean_flow"].contains("err"));
    // 300 collisions per particle of samples leave some rows; all used rows are whole blocks.
    const json& n = band["counts"];
    EXPECT_EQ(n["rows_used"], n["blocks"].get<int>() * n["block_rows"].get<int>());
    EXPECT_LE(n["rows_used"].get<int>(), n["rows_stored"].get<int>());
    expect_units(band, "band");
  }
  // The text gives one heading per band with its class, and a phase speed line only for
  // travelling waves.
  const Outcome text = gpf("waves run");
  ASSERT_EQ(text.status, 0) << text.err;
  for (const json& band : j["bands"]) {
    const std::string cls = band["class"];
    const std::string head = "bins " + std::to_string(band["bins"][0].get<int>()) + "-" +
                             std::to_string(band["bins"][1].get<int>()) + ": " + cls;
    EXPECT_NE(text.out.find(head), std::string::npos) << text.out;
  }
  const bool any_travelling =
      j["bands"][0]["class"] == "travelling waves" || j["bands"][1]["class"] == "travelling waves";
  EXPECT_EQ(text.out.find("phase speed c ") != std::string::npos, any_travelling) << text.out;
}

}  // namespace
