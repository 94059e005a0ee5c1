// The figures library driven directly: which paper figure each kind of sweep is, the table's
// names, the paper's bins in runs of other widths, and the refusals of folders that are not a
// finished sweep, which leave nothing behind.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <string>

#include "common/exit_status.hpp"
#include "figures/paper_figures.hpp"
#include "figures/sweep_figures.hpp"

namespace {

namespace fs = std::filesystem;
using namespace gpf::figures;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string figure_of(std::vector<std::string> keys, double beta_w, double e_n) {
  return std::string(recognise_figure({std::move(keys), beta_w, e_n}).name);
}

TEST(FigureTable, EachSweepKindIsItsFigure) {
  EXPECT_EQ(figure_of({"system.area_fraction"}, 0.9, 0.99), "fig1");
  EXPECT_EQ(figure_of({"system.area_fraction"}, 0.9, kNaN), "fig1");
  EXPECT_EQ(figure_of({"system.area_fraction"}, 0.9, 0.8), "alpha-density");
  EXPECT_EQ(figure_of({"system.area_fraction"}, 0.1, 0.99), "fig4-density");
  EXPECT_EQ(figure_of({"system.area_fraction"}, 0.1, 0.8), "fig4-density");
  EXPECT_EQ(figure_of({"collisions.e_n"}, 0.9, kNaN), "fig2-3");
  EXPECT_EQ(figure_of({"collisions.beta_w"}, kNaN, 0.99), "fig4-roughness");
  // What none of the paper's figures is drawn from.
  EXPECT_EQ(figure_of({"system.area_fraction"}, kNaN, 0.99), "generic");  // walls unknown
  EXPECT_EQ(figure_of({"system.area_fraction", "collisions.e_n"}, 0.9, kNaN), "generic");
  EXPECT_EQ(figure_of({"collisions.e_w"}, 0.9, 0.99), "generic");
  EXPECT_EQ(figure_of({}, 0.9, 0.99), "generic");
}

TEST(FigureTable, NamesAreUniqueAndAnUnknownOneIsRefused) {
  std::set<std::string_view> names;
  for (const PaperFigure& f : paper_figures()) {
    EXPECT_TRUE(names.insert(f.name).second) << f.name;
    EXPECT_EQ(find_figure(f.name), &f);
    EXPECT_NE(f.draw, nullptr);
    EXPECT_FALSE(f.what.empty());
  }
  EXPECT_EQ(names.size(), 6u);
  EXPECT_EQ(paper_figures().back().name, "generic");
  for (const char* unknown : {"fig9", "", "FIG1", "fig2", "generic "})
    EXPECT_EQ(find_figure(unknown), nullptr) << unknown;
}

// Only generic recognises everything; of the others, at most one recognises any sweep, so the
// table's order decides nothing.
TEST(FigureTable, AtMostOnePaperFigureRecognisesASweep) {
  const std::vector<std::vector<std::string>> keys = {
      {"system.area_fraction"}, {"collisions.e_n"}, {"collisions.beta_w"}, {"collisions.e_w"}, {}};
  for (const auto& k : keys)
    for (double beta_w : {0.1, 0.49, 0.5, 0.9, kNaN})
      for (double e_n : {0.5, 0.949, 0.95, 0.99, kNaN}) {
        int n = 0;
        for (const PaperFigure& f : paper_figures())
          if (f.name != "generic" && f.recognises({k, beta_w, e_n})) ++n;
        EXPECT_LE(n, 1) << (k.empty() ? "" : k[0]) << " " << beta_w << " " << e_n;
      }
}

TEST(FigureTable, PaperBinsMapOntoRunsOfOtherWidths) {
  for (int k = 1; k <= 18; ++k) EXPECT_EQ(paper_bin(k, 18), k);
  for (int n : {4, 9, 36}) {
    EXPECT_EQ(paper_bin(1, n), n == 36 ? 2 : 1);
    int last = 0;
    for (int k = 1; k <= 18; ++k) {
      const int b = paper_bin(k, n);
      EXPECT_GE(b, 1);
      EXPECT_LE(b, n);
      EXPECT_GE(b, last) << "n = " << n << ", k = " << k;
      last = b;
    }
  }
  EXPECT_EQ(paper_bin(9, 36), 18);
}

class SweepFigures : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("gpf-test-figures-lib-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  fs::path dir_;
};

TEST_F(SweepFigures, AFolderThatIsNotAFinishedSweepIsRefusedAndNothingIsWritten) {
  FiguresRequest request;
  request.dir = dir_;
  request.quiet = true;
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(draw_sweep_figures(request), gpf::kExitFailure);
  EXPECT_NE(::testing::internal::GetCapturedStderr().find("index.json: no such file"),
            std::string::npos);

  std::ofstream(dir_ / "index.json") << R"({"name": "tiny", "keys": ["collisions.e_n"],
    "points": [{"folder": "e_n=0.9", "status": "pending"}, {"folder": "e_n=0.8"}]})";
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(draw_sweep_figures(request), gpf::kExitFailure);
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("none of the 2 points has a finished run.h5 yet"), std::string::npos) << err;

  std::ofstream(dir_ / "index.json") << R"({"name": "tiny", "points": []})";
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(draw_sweep_figures(request), gpf::kExitFailure);
  EXPECT_NE(::testing::internal::GetCapturedStderr().find("not a gpf sweep index"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(dir_ / "figures"));
}

}  // namespace
