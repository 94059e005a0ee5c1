// gpf plot and gpf figures end to end: the built binary on tiny runs and sweeps in a temporary
// directory. What is checked: the PNGs exist with the requested size and are not blank, SVG and
// PDF by the extension, the CSV beside each figure against run.h5 read here, the figure
// detected from a sweep, the index of what was drawn, and that bad input is one error line, a
// non-zero exit and no file.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "h5md/h5md_reader.hpp"
#include "render/output/png_writer.hpp"

#include "cli_test_support.hpp"

namespace {

namespace fs = std::filesystem;
using gpf_test::Outcome;
using gpf_test::read_json;
using nlohmann::json;

// Milliseconds per run; 9 bins so that bin 10 is out of range.
std::string base_scene(double beta_w, double e_n = 0.9) {
  return "name = \"tiny\"\n[system]\nparticles = 60\nwidth = 9\narea_fraction = 0.3\n"
         "[collisions]\ne_n = " +
         std::to_string(e_n) + "\nbeta_w = " + std::to_string(beta_w) +
         "\n[run]\nwarmup = 50\nsample = 300\n[stats]\nbins = 9\n"
         "pair_range = 3\n";
}

std::set<std::string> listing(const fs::path& dir) {
  std::set<std::string> names;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    names.insert(fs::relative(e.path(), dir).string());
  return names;
}

// The number of distinct colours in the image, up to a cap: a blank or one-colour image has 1.
int distinct_colours(const gpf::render::Image& im) {
  std::set<std::uint32_t> seen;
  for (std::size_t i = 0; i + 3 < im.rgba.size() && seen.size() < 50; i += 4)
    seen.insert(im.rgba[i] | im.rgba[i + 1] << 8 | im.rgba[i + 2] << 16);
  return static_cast<int>(seen.size());
}

class PlotCommand : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("gpf-test-plot-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    std::ofstream(dir_ / "tiny.toml") << base_scene(0.9);
    run_ok_ = gpf("run tiny.toml --out run --quiet").status == 0;
    // The same with its density-wave field and a second band, for the wave pictures.
    std::ofstream(dir_ / "waves.toml") << base_scene(0.9) << "[waves]\nenabled = true\n"
                                       << "bands = [[4, 6]]\n";
    run_ok_ = run_ok_ && gpf("run waves.toml --out waves --quiet").status == 0;
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  void SetUp() override { ASSERT_TRUE(run_ok_) << "the tiny run failed"; }

  static Outcome gpf(const std::string& args) { return gpf_test::run_gpf(dir_, dir_ / ".", args); }

  // Runs a failing gpf plot and checks that it printed one line, returned status, and left the
  // run directory as it was.
  void expect_refused(const std::string& args, int status, const std::string& words) {
    const auto before = listing(dir_ / "run");
    const Outcome o = gpf("plot " + args);
    EXPECT_EQ(o.status, status) << args << "\n" << o.err;
    EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err;
    EXPECT_NE(o.err.find(words), std::string::npos) << o.err;
    EXPECT_EQ(o.err.rfind("gpf: error: ", 0), 0u) << o.err;
    EXPECT_EQ(listing(dir_ / "run"), before) << args;
  }

  static fs::path dir_;
  static bool run_ok_;
};
fs::path PlotCommand::dir_;
bool PlotCommand::run_ok_ = false;

}  // namespace

TEST_F(PlotCommand, EveryKindMakesAPngOfTheRequestedSize) {
  for (const char* what : {"vdf", "profiles", "gx", "cxx", "tails"}) {
    const fs::path out = dir_ / (std::string(what) + ".png");
    const Outcome o = gpf(std::string("plot run/run.h5 --what ") + what + " --size 640x480 --out " +
                          out.string());
    ASSERT_EQ(o.status, 0) << what << ": " << o.err;
    const gpf::render::Image im = gpf::render::read_png(out);
    EXPECT_EQ(im.width, 640) << what;
    EXPECT_EQ(im.height, 480) << what;
    // Axes, text, series in several colours: far more than a blank image's one colour.
    EXPECT_GT(distinct_colours(im), 10) << what;
  }
  // The default name is next to run.h5, and a directory stands for its run.h5.
  const Outcome o = gpf("plot run --what profiles --size 320x240 --bins 2,9");
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_EQ(gpf::render::read_png(dir_ / "run" / "plot-profiles.png").width, 320);
  fs::remove(dir_ / "run" / "plot-profiles.png");
}

TEST_F(PlotCommand, DensityWavePicturesInEveryFrameAndBand) {
  const std::vector<std::string> args = {"--what spacetime", "--what spacetime --frame lab",
                                         "--what spacetime --frame wave --band 1",
                                         "--what structure", "--what spectrum --band 1"};
  for (std::size_t i = 0; i < args.size(); ++i) {
    const fs::path out = dir_ / ("wave" + std::to_string(i) + ".png");
    const Outcome o = gpf("plot waves " + args[i] + " --size 640x480 --out " + out.string());
    ASSERT_EQ(o.status, 0) << args[i] << ": " << o.err;
    const gpf::render::Image im = gpf::render::read_png(out);
    EXPECT_EQ(im.width, 640) << args[i];
    EXPECT_EQ(im.height, 480) << args[i];
    EXPECT_GT(distinct_colours(im), 10) << args[i];
  }
  const Outcome o = gpf("plot waves --what structure --size 320x240");
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_EQ(gpf::render::read_png(dir_ / "waves" / "plot-structure.png").width, 320);
}

TEST_F(PlotCommand, DensityWavePicturesRefuseWhatTheRunCannotShow) {
  expect_refused("waves --what spacetime --frame comoving", 2,
                 "--frame: \"comoving\" is not a frame; allowed: \"lab\", \"mean_flow\"");
  expect_refused("waves --what spectrum --band 2", 2, "--band 2: the run has bands 0..1");
  expect_refused("waves --what structure --band -1", 2, "--band -1");
  expect_refused("run --what spacetime", 2, "holds no density-wave field (/observables/waves)");
}

TEST_F(PlotCommand, BadInputIsOneErrorLineAndNoFile) {
  expect_refused("run/run.h5 --what histogram", 2, "not one of vdf, profiles, gx, cxx, tails");
  expect_refused("run/run.h5 --what vdf --bins 10", 2, "numbered 1..9");
  expect_refused("run/run.h5 --what vdf --bins 0,1", 2, "numbered 1..9");
  expect_refused("run/run.h5 --what vdf --bins 1,x", 2, "'x' is not a bin");
  expect_refused("run/run.h5 --what vdf --size 20x", 2, "--size");
  // An output whose extension names no format: one line naming the ones allowed, exit 2 (this
  // used to write a PNG under any name).
  expect_refused("run/run.h5 --what vdf --out run/x.jpg", 2,
                 "--out run/x.jpg: unknown extension '.jpg'; allowed: .png, .svg, .pdf");
  expect_refused("run/run.h5 --what gx --out run/x", 2, "--out run/x: no extension");
  expect_refused("waves --what spacetime --out run/x.svgz", 2, "unknown extension '.svgz'");
  expect_refused("run/missing.h5 --what vdf", 1, "missing.h5: no such file");
  std::ofstream(dir_ / "run" / "fake.h5") << "not hdf5\n";
  expect_refused("run/fake.h5 --what vdf", 1, "fake.h5: not an HDF5 file");
  fs::remove(dir_ / "run" / "fake.h5");
  expect_refused("run/run.h5 --what vdf --out run/no/such/dir/x.png", 1, "x.png");
}

namespace {

// The data rows of a figure's CSV: after its '#' comments and its header (checked), each split
// at commas (the labels of these plots have none).
std::vector<std::vector<std::string>> data_rows(const fs::path& csv, const std::string& header) {
  std::ifstream in(csv);
  EXPECT_TRUE(in.good()) << csv;
  std::vector<std::vector<std::string>> rows;
  std::string line;
  bool header_seen = false;
  while (std::getline(in, line)) {
    if (line.rfind('#', 0) == 0) continue;
    if (!header_seen) {
      EXPECT_EQ(line, header) << csv;
      header_seen = true;
      continue;
    }
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string item; std::getline(ss, item, ',');) f.push_back(item);
    if (!line.empty() && line.back() == ',') f.emplace_back();
    rows.push_back(f);
  }
  return rows;
}

double number(const std::string& s) {
  return s.empty() ? std::nan("") : std::stod(s);
}

}  // namespace

TEST_F(PlotCommand, SvgAndPdfByTheExtensionWithTheirDataAsCsv) {
  const fs::path svg = dir_ / "profiles.svg", pdf = dir_ / "gx.pdf";
  Outcome o = gpf("plot run --what profiles --size 900x400 --out " + svg.string());
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_EQ(o.out, svg.string() + "\n" + (dir_ / "profiles.csv").string() + "\n");
  EXPECT_EQ(gpf_test::read_text(svg).rfind("<?xml", 0), 0u);
  EXPECT_NE(gpf_test::read_text(svg).find("width=\"675pt\" height=\"300pt\""), std::string::npos);
  o = gpf("plot run --what gx --bins 2,5 --size 640x480 --out " + pdf.string());
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_EQ(gpf_test::read_text(pdf).rfind("%PDF-", 0), 0u);

  // The profiles' data against run.h5 read here: y/W, U_x / velocity_scale with its error, and
  // T, nu likewise, panel by panel, bin by bin.
  const gpf::H5mdReader r(dir_ / "run" / "run.h5");
  const auto values = [&](const std::string& p) { return r.read(p).values; };
  const auto& sc = r.header().scales;
  const std::vector<double> y = values("profiles/y");
  const std::size_t bins = y.size();
  const auto rows = data_rows(dir_ / "profiles.csv", "panel,series,x,y,y_err");
  ASSERT_EQ(rows.size(), 3 * bins);
  const char* fields[] = {"Ux", "T", "nu"};
  const double scales[] = {sc.velocity, sc.temperature, 1.0};
  for (int p = 0; p < 3; ++p) {
    const std::vector<double> v = values(std::string("profiles/") + fields[p]);
    const std::vector<double> e = values(std::string("profiles/") + fields[p] + "_err");
    for (std::size_t b = 0; b < bins; ++b) {
      const auto& row = rows[p * bins + b];
      ASSERT_EQ(row.size(), 5u);
      EXPECT_EQ(row[0], std::to_string(p + 1));
      EXPECT_NEAR(number(row[2]), y[b] / sc.width, 1e-9);
      EXPECT_NEAR(number(row[3]), v[b] / scales[p], 1e-9 * std::fabs(v[b] / scales[p]) + 1e-12);
      EXPECT_NEAR(number(row[4]), e[b] / scales[p], 1e-9 * std::fabs(e[b] / scales[p]) + 1e-12);
    }
  }
  // g(x) of bins 2 and 5 with the counting error, then the reference g = 1.
  const std::vector<double> dx = values("pair_correlation/dx");
  const std::vector<double> g = values("pair_correlation/g");
  const std::vector<double> ge = values("pair_correlation/g_err");
  const auto gx = data_rows(dir_ / "gx.csv", "panel,series,x,y,y_err");
  ASSERT_EQ(gx.size(), 2 + 2 * dx.size());
  EXPECT_EQ(gx[0][1], "uncorrelated (g = 1)");
  int checked = 0;
  for (std::size_t k = 0; k < 2; ++k)
    for (std::size_t i = 0; i < dx.size(); ++i) {
      const auto& row = gx[2 + k * dx.size() + i];
      const std::size_t bin = k == 0 ? 1 : 4;  // 0-based rows of bins 2 and 5
      EXPECT_EQ(row[1], k == 0 ? "bin 2" : "bin 5");
      EXPECT_NEAR(number(row[2]), dx[i], 1e-12);
      const double want = g[bin * dx.size() + i], err = ge[bin * dx.size() + i];
      if (std::isfinite(want)) {
        EXPECT_NEAR(number(row[3]), want, 1e-9 * std::fabs(want) + 1e-12);
        EXPECT_NEAR(number(row[4]), err, 1e-9 * std::fabs(err) + 1e-12);
        ++checked;
      } else {
        EXPECT_EQ(row[3], "");
      }
    }
  EXPECT_GT(checked, 10);
}

namespace {

class Figures : public gpf_test::ScratchTest {
 protected:
  Figures() : ScratchTest("gpf-test-figures") {}

  // Sweeps the tiny scene over sweep_line into DIR/out and draws its figures at 400x300.
  json sweep_and_draw(double beta_w, const std::string& sweep_line, double e_n = 0.9) {
    std::ofstream(dir_ / "s.toml") << base_scene(beta_w, e_n) << "[sweep]\n" << sweep_line << "\n";
    const Outcome s = gpf("sweep s.toml --out out -j 2 --quiet");
    EXPECT_EQ(s.status, 0) << s.err;
    const Outcome f = gpf("figures out --size 400x300 --quiet");
    EXPECT_EQ(f.status, 0) << f.err;
    return read_json(dir_ / "out" / "figures" / "figures.json");
  }

  // Every panel listed exists as a 400x300 PNG with its data file; returns their file names.
  std::set<std::string> check_panels(const json& index) {
    std::set<std::string> files;
    for (const json& p : index.at("panels")) {
      const std::string f = p.at("file");
      files.insert(f);
      EXPECT_EQ(p.at("data"), fs::path(f).replace_extension(".csv").string());
      EXPECT_TRUE(fs::exists(dir_ / "out" / "figures" / p.at("data").get<std::string>())) << f;
      const gpf::render::Image im = gpf::render::read_png(dir_ / "out" / "figures" / f);
      EXPECT_EQ(im.width, 400) << f;
      EXPECT_EQ(im.height, 300) << f;
      EXPECT_GT(distinct_colours(im), 10) << f;
    }
    return files;
  }
};

}  // namespace

TEST_F(Figures, AreaFractionSweepWithSmoothWallsIsFigure1) {
  const json index = sweep_and_draw(0.9, "\"system.area_fraction\" = [0.2, 0.3]", 0.99);
  EXPECT_EQ(index.at("figure"), "fig1");
  // figures.json names the build that made the runs it drew.
  const json summary = read_json(dir_ / "out" / "area_fraction=0.2" / "summary.json");
  EXPECT_EQ(index.at("runs_commit"), summary.at("commit"));
  // fig1a-Kn: the measured Kn of the centre bins and Enskog's at their measured nu, a point per
  // run each; the measured one from the collision rate, which a gas of 60 disks in 9 bins has.
  std::ifstream kn(dir_ / "out" / "figures" / "fig1a-Kn.csv");
  int measured = 0, formula = 0;
  for (std::string line; std::getline(kn, line);) {
    if (line.find("measured, bins 9-10") != std::string::npos) {
      ++measured;
      const std::size_t err = line.rfind(','), y = line.rfind(',', err - 1);
      EXPECT_GT(std::stod(line.substr(y + 1, err - y - 1)), 0) << line;
    }
    formula += line[0] != '#' && line.find("Enskog") != std::string::npos;
  }
  EXPECT_EQ(measured, 2);
  EXPECT_EQ(formula, 2);
  EXPECT_EQ(index.at("fixed").at("collisions.beta_w"), 0.9);
  EXPECT_EQ(index.at("points_used").size(), 2u);
  const auto files = check_panels(index);
  for (const char* f : {"fig1a-ux-bin1.png", "fig1a-uy-bin9.png", "fig1a-Kn.png", "fig1b-Ux.png",
                        "fig1b-T.png", "fig1b-nu.png"})
    EXPECT_EQ(files.count(f), 1u) << f;
}

TEST_F(Figures, RoughWallsAndDissipationSweepsAreTheirFigures) {
  const json rough = sweep_and_draw(0.1, "\"system.area_fraction\" = [0.2, 0.3]");
  EXPECT_EQ(rough.at("figure"), "fig4-density");
  EXPECT_EQ(check_panels(rough), (std::set<std::string>{"fig4-ux-bin1.png", "fig4-ux-bin9.png",
                                                        "fig4-uy-bin1.png", "fig4-uy-bin9.png"}));
  fs::remove_all(dir_ / "out");
  // Dissipative disks swept in density: the tails' dependence on the mean density.
  const json density = sweep_and_draw(0.9, "\"system.area_fraction\" = [0.2, 0.3]", 0.8);
  EXPECT_EQ(density.at("figure"), "alpha-density");
  EXPECT_EQ(check_panels(density).count("alpha-density.png"), 1u);
  fs::remove_all(dir_ / "out");
  const json en = sweep_and_draw(0.9, "\"collisions.e_n\" = [0.95, 0.8]");
  EXPECT_EQ(en.at("figure"), "fig2-3");
  const auto files = check_panels(en);
  for (const char* f :
       {"fig2a-alpha.png", "fig2a-alpha-umin-x.png", "fig2a-alpha-umin-y.png", "fig2a-ux-bin5.png",
        "fig2b-uy-bin14.png", "fig2b-uy-mirror.png", "fig3a-nu.png", "fig3b-g-en0.8.png",
        "fig3b-cxx-en0.8.png", "fig3b-g-en0.95.png"})
    EXPECT_EQ(files.count(f), 1u) << f;
  const auto csv_lines = [&](const std::string& file, const std::string& series) {
    std::ifstream in(dir_ / "out" / "figures" / file);
    std::vector<std::string> rows;
    for (std::string line; std::getline(in, line);)
      if (line.find(series) != std::string::npos && line[0] != '#') rows.push_back(line);
    return rows;
  };
  // C_xx about the bin-instantaneous mean (the default): the offset -1/(n-1) of each of the 3
  // bins, a level of 2 points, between -1 (n = 2) and 0.
  const auto base = csv_lines("fig3b-cxx-en0.8.csv", "\u22121/(n\u22121)");
  EXPECT_EQ(base.size(), 6u);
  for (const std::string& row : base) {
    const std::size_t err = row.rfind(','), y = row.rfind(',', err - 1);  // ...,x,y,y_err
    const double v = std::stod(row.substr(y + 1, err - y - 1));
    EXPECT_LT(v, 0) << row;
    EXPECT_GT(v, -1) << row;
  }
  // The mirror panel draws bin 14 against -u_y: its first point (the histogram's lowest u) lies
  // at the highest x, the negative of bin 5's first.
  const auto first_x = [&](const std::string& series) {
    const std::string row = csv_lines("fig2b-uy-mirror.csv", series).at(0);
    const std::size_t err = row.rfind(','), y = row.rfind(',', err - 1), x = row.rfind(',', y - 1);
    return std::stod(row.substr(x + 1, y - x - 1));
  };
  // (The first rows of both are the smallest e_n's, drawn first.)
  EXPECT_DOUBLE_EQ(first_x("bin 14, P"), -first_x("bin 5, P"));
  EXPECT_GT(first_x("bin 14, P"), 0);
  // fig2a-alpha draws a Gaussian's alpha over the same fit ranges beside each exponent (one
  // value per point), and fig2a-alpha-umin the Gaussian curve and the paper's value.
  EXPECT_EQ(csv_lines("fig2a-alpha.csv", "of a Gaussian, same fit ranges").size(), 4u);
  // The Gaussian's alpha climbs past the data's within a few u_min: at least its first two.
  EXPECT_GE(csv_lines("fig2a-alpha-umin-x.csv", "Gaussian (exact bin probabilities)").size(), 2u);
  EXPECT_EQ(csv_lines("fig2a-alpha-umin-y.csv", "paper").size(), 2u);
}

TEST_F(Figures, UnfinishedPointsAreListedAndBadDirectoriesRefused) {
  std::ofstream(dir_ / "s.toml") << base_scene(0.5)
                                 << "[sweep]\n\"collisions.beta_w\" = [0.1, 0.5]\n";
  ASSERT_EQ(gpf("sweep s.toml --out out --quiet").status, 0);
  fs::remove(dir_ / "out" / "beta_w=0.5" / "run.h5");  // as if that point were still running
  const Outcome f = gpf("figures out --size 400x300 --out figs --quiet");
  ASSERT_EQ(f.status, 0) << f.err;
  const json index = read_json(dir_ / "figs" / "figures.json");
  EXPECT_EQ(index.at("figure"), "fig4-roughness");
  ASSERT_EQ(index.at("points_used").size(), 1u);
  ASSERT_EQ(index.at("points_missing").size(), 1u);
  EXPECT_EQ(index.at("points_missing")[0].at("folder"), "beta_w=0.5");

  // No point finished, and no sweep at all: one error line, nothing written.
  fs::remove(dir_ / "out" / "beta_w=0.1" / "run.h5");
  const Outcome none = gpf("figures out --out figs2");
  EXPECT_EQ(none.status, 1);
  EXPECT_NE(none.err.find("none of the 2 points has a finished run.h5"), std::string::npos)
      << none.err;
  EXPECT_FALSE(fs::exists(dir_ / "figs2"));
  const Outcome nodir = gpf("figures nowhere");
  EXPECT_EQ(nodir.status, 1);
  EXPECT_NE(nodir.err.find("nowhere/index.json: no such file"), std::string::npos) << nodir.err;
  EXPECT_EQ(std::count(nodir.err.begin(), nodir.err.end(), '\n'), 1) << nodir.err;
  EXPECT_FALSE(fs::exists(dir_ / "nowhere"));
}

TEST_F(Figures, PanelsAsSvgOrPdfByTheFormatOption) {
  std::ofstream(dir_ / "s.toml") << base_scene(0.5)
                                 << "[sweep]\n\"collisions.beta_w\" = [0.1, 0.5]\n";
  ASSERT_EQ(gpf("sweep s.toml --out out --quiet").status, 0);
  for (const char* format : {"svg", "pdf"}) {
    const Outcome f = gpf(std::string("figures out --size 400x300 --quiet --format ") + format +
                          " --out " + format);
    ASSERT_EQ(f.status, 0) << f.err;
    const json index = read_json(dir_ / format / "figures.json");
    ASSERT_EQ(index.at("panels").size(), 2u);  // P(u_x) and P(c_x) of bin 1
    EXPECT_EQ(index.at("panels")[1].at("file"), std::string("fig5-cx-bin1.") + format);
    const std::string file = index.at("panels")[0].at("file");
    EXPECT_EQ(file, std::string("fig4-inset-ux-bin1.") + format);
    const std::string text = gpf_test::read_text(dir_ / format / file);
    EXPECT_EQ(text.rfind(std::string(format) == "svg" ? "<?xml" : "%PDF-", 0), 0u) << file;
    EXPECT_TRUE(fs::exists(dir_ / format / "fig4-inset-ux-bin1.csv"));
  }
  const Outcome bad = gpf("figures out --format jpg --out bad");
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.err.find("--format 'jpg' is not one of png, svg, pdf"), std::string::npos)
      << bad.err;
  EXPECT_FALSE(fs::exists(dir_ / "bad"));
}

TEST_F(Figures, OtherSweepsGetGenericPanels) {
  const json index = sweep_and_draw(0.9, "\"system.seed\" = [1, 2]");
  EXPECT_EQ(index.at("figure"), "generic");
  const auto files = check_panels(index);
  EXPECT_EQ(files, (std::set<std::string>{"vdf-ux-bin1.png", "vdf-ux-bin5.png", "vdf-ux-bin9.png",
                                          "profiles-Ux.png", "profiles-T.png", "profiles-nu.png"}));
}
