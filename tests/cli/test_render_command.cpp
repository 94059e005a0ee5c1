// gpf render end to end: a tiny run with a trajectory drawn again, with overrides, and every
// error the command promises to report in one line.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "h5md/h5md_reader.hpp"
#include "render/output/png_writer.hpp"

#include "cli_test_support.hpp"

namespace {

namespace fs = std::filesystem;
using gpf_test::Outcome;

const char* kScene = R"(name = "stored"
[system]
particles = 100
width = 11
area_fraction = 0.3
[collisions]
e_n = 0.9
[run]
warmup = 20
sample = 40
[output]
trajectory_every = 0.5
[render]
width = 96
height = 64
color_by = "density"
)";

class RenderCommand : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // One stored run for all tests (a --set override too, to check it is carried over).
    dir() = fs::temp_directory_path() / ("gpf-test-render-" + std::to_string(::getpid()));
    fs::remove_all(dir());
    fs::create_directories(dir() / "work");
    std::ofstream(dir() / "stored.toml") << kScene;
    const Outcome o = gpf_test::run_gpf(
        dir() / "work", dir(),
        "run '" + (dir() / "stored.toml").string() + "' --out run --quiet --set render.height=72");
    ASSERT_EQ(o.status, 0) << o.err;
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(dir(), ec);
  }
  static fs::path& dir() {
    static fs::path d;
    return d;
  }
  Outcome gpf(const std::string& args) { return gpf_test::run_gpf(dir() / "work", dir(), args); }
  static std::size_t frames_in(const fs::path& d) {
    std::size_t n = 0;
    for (const auto& e : fs::directory_iterator(d))
      n += e.path().filename().string().starts_with("frame_");
    return n;
  }
};

}  // namespace

TEST_F(RenderCommand, DrawsEveryStoredFrameWithTheRunsSettingsAndItsOverrides) {
  const std::size_t stored = gpf::H5mdReader(dir() / "work/run/run.h5").frames();
  ASSERT_GT(stored, 3u);
  const Outcome o = gpf("render run/run.h5 --quiet --set render.spacetime=true");
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_EQ(frames_in(dir() / "work/run/render/frames"), stored);
  const gpf::render::Image first =
      gpf::render::read_png(dir() / "work/run/render/frames/frame_000000.png");
  EXPECT_EQ(first.width, 96);   // from the scene file
  EXPECT_EQ(first.height, 72);  // from the run's --set
  const gpf::render::Image st = gpf::render::read_png(dir() / "work/run/render/spacetime.png");
  EXPECT_EQ(st.width, 96);
  // Same trajectory, same settings: the same pixels again (frames are deterministic).
  const Outcome again = gpf("render run/run.h5 --quiet --out again --set render.spacetime=true");
  ASSERT_EQ(again.status, 0) << again.err;
  const auto bytes = [](const fs::path& p) { return gpf_test::read_text(p); };
  EXPECT_EQ(bytes(dir() / "work/run/render/frames/frame_000003.png"),
            bytes(dir() / "work/again/frames/frame_000003.png"));
}

// A run's folder stands for its run.h5, as for gpf plot and gpf export.
TEST_F(RenderCommand, TakesTheRunsFolder) {
  const Outcome o = gpf("render run --quiet --out by-folder");
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_EQ(frames_in(dir() / "work/by-folder/frames"),
            gpf::H5mdReader(dir() / "work/run/run.h5").frames());
}

TEST_F(RenderCommand, ColourCameraPanelsAndMovieCanBeChanged) {
  const Outcome o =
      gpf("render run/run.h5 --quiet --out other --color ux --camera wall --gl auto --movie "
          "--set 'render.x_range=[0,10]' --set render.width=160 --set render.height=90 "
          "--set 'render.panels=[{kind=\"pdf_ux\",bins=[1]}]'");
  ASSERT_EQ(o.status, 0) << o.err;
  const gpf::render::Image f = gpf::render::read_png(dir() / "work/other/frames/frame_000001.png");
  EXPECT_EQ(f.width, 160);
  EXPECT_EQ(gpf_test::probe_movie(dir() / "work/other/movie.mp4").frames,
            long(frames_in(dir() / "work/other/frames")));
  EXPECT_FALSE(fs::exists(dir() / "work/other/spacetime.png"));  // not asked for
}

TEST_F(RenderCommand, ErrorsAreOneLineNamingWhatIsWrong) {
  Outcome o = gpf("render nowhere/run.h5");
  EXPECT_EQ(o.status, 1);
  EXPECT_NE(o.err.find("nowhere/run.h5: no such file"), std::string::npos) << o.err;
  // A run without trajectory.
  std::ofstream(dir() / "plain.toml")
      << std::string(kScene).substr(0, std::string(kScene).find("[output]"));
  ASSERT_EQ(gpf("run '" + (dir() / "plain.toml").string() + "' --out plain --quiet").status, 0);
  o = gpf("render plain/run.h5");
  EXPECT_EQ(o.status, 1);
  EXPECT_NE(o.err.find("plain/run.h5: holds no trajectory"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("output.trajectory_every > 0"), std::string::npos) << o.err;
  o = gpf("render run/run.h5 --color vx");
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(
      o.err.find(
          "--color vx is not a field; allowed: \"ux\", \"uy\", \"speed\", \"cx\" or \"density\""),
      std::string::npos)
      << o.err;
  o = gpf("render run/run.h5 --set run.sample=5");
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("allowed: render.KEY=VALUE or movie.KEY=VALUE"), std::string::npos);
  o = gpf("render run/run.h5 --camera window");
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("run.h5:/parameters/scene: render.x_range is missing"), std::string::npos)
      << o.err;
  std::ofstream(dir() / "work/junk.h5") << "not hdf5";
  o = gpf("render junk.h5");
  EXPECT_EQ(o.status, 1);
  EXPECT_NE(o.err.find("junk.h5"), std::string::npos) << o.err;
  for (const std::string& err : {o.err}) EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1);
}

TEST_F(RenderCommand, RunTakesAGlBackendThatOverridesTheScene) {
  Outcome o = gpf("run '" + (dir() / "stored.toml").string() +
                  "' --out gl --quiet --gl vulkan --set render.every=5");
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("--gl"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("osmesa"), std::string::npos) << o.err;
  // A backend this machine has: the run draws with it, and summary.json records it.
  for (const std::string gl : {"osmesa", "egl"}) {
    o = gpf("run '" + (dir() / "stored.toml").string() + "' --out gl-" + gl +
            " --quiet --set render.every=5 --set render.gl=auto --gl " + gl);
    if (o.status != 0 && o.err.find("OpenGL context") != std::string::npos) continue;  // absent
    ASSERT_EQ(o.status, 0) << o.err;
    const auto s = gpf_test::read_json(dir() / "work" / ("gl-" + gl) / "summary.json");
    EXPECT_EQ(s["scene"]["render"]["gl"], gl);
  }
}

TEST_F(RenderCommand, XRangeAndWallDepthFlagsAreTheSceneKeys) {
  // The flags are --set render.x_range / render.wall_depth in another spelling: the same pixels.
  const std::string size =
      "render run/run.h5 --quiet --set render.width=160 --set render.height=90 ";
  const std::string common = size + "--camera wall ";
  Outcome o = gpf(common + "--out flags --x-range -3,9 --wall-depth 3");
  ASSERT_EQ(o.status, 0) << o.err;
  o = gpf(common + "--out sets --set 'render.x_range=[-3,9]' --set render.wall_depth=3");
  ASSERT_EQ(o.status, 0) << o.err;
  o = gpf(common + "--out deeper --x-range -3,9 --wall-depth 6");
  ASSERT_EQ(o.status, 0) << o.err;
  const auto frame = [&](const std::string& out) {
    return gpf_test::read_text(dir() / "work" / out / "frames/frame_000002.png");
  };
  EXPECT_EQ(frame("flags"), frame("sets"));
  EXPECT_NE(frame("flags"), frame("deeper"));  // so --wall-depth does reach the camera
  // A window camera over another range differs too (--x-range is not ignored).
  o = gpf(size + "--out window --camera window --x-range 0,12");
  ASSERT_EQ(o.status, 0) << o.err;
  o = gpf(size + "--out window2 --camera window --x-range 6,18");
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_NE(frame("window"), frame("window2"));
}

TEST_F(RenderCommand, ComovingVelocityIsTheSceneKeysOrThePhaseSpeedOfTheWaves) {
  const std::string size =
      "render run/run.h5 --quiet --set render.width=160 --set render.height=90 ";
  Outcome o = gpf(size + "--out vflag --comoving-velocity 3.5");
  ASSERT_EQ(o.status, 0) << o.err;
  o = gpf(size + "--out vset --set render.comoving=true --set render.comoving_velocity=3.5");
  ASSERT_EQ(o.status, 0) << o.err;
  o = gpf(size + "--out vmean --set render.comoving=true");
  ASSERT_EQ(o.status, 0) << o.err;
  const auto frame = [&](const std::string& out) {
    return gpf_test::read_text(dir() / "work" / out / "frames/frame_000002.png");
  };
  EXPECT_EQ(frame("vflag"), frame("vset"));
  EXPECT_NE(frame("vflag"), frame("vmean"));  // not the mean flow's camera
  const auto one_line = [](const Outcome& out) {
    EXPECT_EQ(std::count(out.err.begin(), out.err.end(), '\n'), 1) << out.err;
  };
  o = gpf("render run/run.h5 --comoving-velocity fast");
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("--comoving-velocity fast is not a number or \"waves\""), std::string::npos)
      << o.err;
  one_line(o);
  // This run has no [waves]: nothing measured to move with.
  o = gpf("render run/run.h5 --comoving-velocity waves");
  EXPECT_EQ(o.status, 1);
  EXPECT_NE(o.err.find("holds no measured phase speed"), std::string::npos) << o.err;
  one_line(o);
}

TEST_F(RenderCommand, ComovingVelocityWavesTakesThePhaseSpeedOfBandZero) {
  // A field without a travelling wave (the small channel of kScene): nothing to move with.
  std::ofstream(dir() / "calm.toml") << kScene << "[waves]\nenabled = true\n";
  Outcome o = gpf("run '" + (dir() / "calm.toml").string() +
                  "' --out calm --quiet --set run.sample=500 --set output.trajectory_every=4");
  ASSERT_EQ(o.status, 0) << o.err;
  o = gpf("render calm/run.h5 --quiet --out cv --comoving-velocity waves");
  EXPECT_EQ(o.status, 1);
  EXPECT_NE(o.err.find("not travelling waves"), std::string::npos) << o.err;
  // The wave channel of scenes/density-waves.toml, shortened (L = 190 d): its slugs travel
  // within a few hundred collisions per particle, and gpf waves classes them travelling waves.
  std::ofstream(dir() / "waves.toml") << R"(name = "waves"
[system]
particles = 1500
width = 31
area_fraction = 0.2
[collisions]
e_n = 0.8
beta_w = 0.9
[run]
warmup = 500
sample = 300
[waves]
enabled = true
[output]
trajectory_every = 4
[render]
width = 96
height = 64
)";
  o = gpf("run '" + (dir() / "waves.toml").string() + "' --out waves --quiet");
  ASSERT_EQ(o.status, 0) << o.err;
  const double c = gpf::H5mdReader(dir() / "work" / "waves" / "run.h5")
                       .read("waves/band_0/analysis/phase_speed")
                       .values.at(0);
  ASSERT_TRUE(std::isfinite(c));
  o = gpf("render waves/run.h5 --quiet --out wv --comoving-velocity waves");
  ASSERT_EQ(o.status, 0) << o.err;
  char number[64];
  std::snprintf(number, sizeof number, "%.17g", c);
  o = gpf(std::string("render waves/run.h5 --quiet --out wn --comoving-velocity ") + number);
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_EQ(gpf_test::read_text(dir() / "work" / "wv" / "frames/frame_000002.png"),
            gpf_test::read_text(dir() / "work" / "wn" / "frames/frame_000002.png"));
}

TEST_F(RenderCommand, XRangeAndWallDepthErrorsNameTheFlagOrTheKey) {
  const auto one_line = [](const Outcome& o) {
    EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err;
  };
  // Not numbers: the flag itself is named, with what it allows.
  for (const std::string bad : {"5", "a,b", "1,2,3", "1, 2", ","}) {
    const Outcome o = gpf("render run/run.h5 --camera window --x-range '" + bad + "'");
    EXPECT_EQ(o.status, 2) << bad;
    EXPECT_NE(o.err.find("--x-range " + bad + " is not two numbers; allowed: X0,X1"),
              std::string::npos)
        << o.err;
    one_line(o);
  }
  Outcome o = gpf("render run/run.h5 --camera wall --x-range 0,5 --wall-depth deep");
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("--wall-depth deep is not a number; allowed: D in d, 0 < D <= "),
            std::string::npos)
      << o.err;
  one_line(o);
  // Numbers out of range: the scene's own validation, naming the key.
  o = gpf("render run/run.h5 --camera window --x-range 9,2");
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("render.x_range"), std::string::npos) << o.err;
  one_line(o);
  o = gpf("render run/run.h5 --camera window --x-range 0,1000");  // longer than L (~24 d)
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("render.x_range"), std::string::npos) << o.err;
  one_line(o);
  o = gpf("render run/run.h5 --camera wall --x-range 0,5 --wall-depth 12");  // W = 11
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("render.wall_depth"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("0 < wall_depth <= system.width"), std::string::npos) << o.err;
  one_line(o);
  o = gpf("render run/run.h5 --camera wall --x-range 0,5 --wall-depth -1");
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("wall_depth"), std::string::npos) << o.err;
  one_line(o);
}
