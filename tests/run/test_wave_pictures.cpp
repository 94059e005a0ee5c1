// The density-wave pictures of a run and the camera that moves with the waves: a frame session
// with render.comoving_velocity puts its camera at V t mod L; DIR/spacetime.png from a band's
// field has the frame's size; the waves' frame needs a phase speed.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <utility>

#include "render/output/png_writer.hpp"
#include "run/frame_session.hpp"
#include "run/wave_pictures.hpp"
#include "scene/scene.hpp"

namespace gpf {
namespace {

Scene camera_scene(const std::string& extra) {
  return parse_scene(R"(name = "camera"
[system]
particles = 40
width = 6
area_fraction = 0.3
[render]
every = 1
width = 160
height = 90
comoving = true
)" + extra,
                     "camera.toml");
}

Snapshot disks_at(double t, const Scene& s) {
  Snapshot snap;
  snap.time = t;
  snap.length = s.engine.length;
  snap.width = s.engine.width;
  for (int i = 0; i < 40; ++i) {
    snap.x.push_back(0.4 * i);
    snap.y.push_back(1 + 0.1 * i);
    snap.vx.push_back(7.0);  // the mean c_x, which the constant velocity must ignore
    snap.vy.push_back(0);
  }
  return snap;
}

}  // namespace

TEST(WaveCamera, ComovingVelocityMovesTheCameraAtVTimesTModL) {
  const Scene s = camera_scene("comoving_velocity = -2.5\n");
  ASSERT_TRUE(s.render.comoving_velocity.has_value());
  std::unique_ptr<FrameSession> session;
  try {
    session = std::make_unique<FrameSession>(s);
  } catch (const std::runtime_error& e) {
    GTEST_SKIP() << e.what();
  }
  const double L = s.engine.length;
  for (double t : {0.7, 5.3, 41.0, 1234.5}) {
    session->draw(disks_at(t, s), 0);
    double want = std::fmod(-2.5 * t, L);
    if (want < 0) want += L;
    // fmod is exact: the one rounding is that of the product -2.5 t.
    EXPECT_NEAR(session->offset(), want, 1e-12 * std::max(1.0, 2.5 * t)) << t;
  }
  // Without comoving_velocity the mean c_x moves it: 7 (t1 - t0) from the first frame.
  FrameSession mean_flow(camera_scene(""));
  mean_flow.draw(disks_at(1.0, s), 0);
  mean_flow.draw(disks_at(1.5, s), 0);
  EXPECT_NEAR(mean_flow.offset(), 3.5, 1e-12);
}

namespace {

// A band of 32 columns and 24 rows with a bump moving at 1.5 d per time in the lab.
WaveBandRecord synthetic_band() {
  WaveBandRecord b;
  b.bin_lo = 1, b.bin_hi = 18;
  b.rows = 24, b.columns = 32;
  b.dx = 1, b.band_height = 10, b.sample_every = 0.5, b.frame_velocity = 1, b.origin_time = 3;
  for (std::size_t r = 0; r < b.rows; ++r) {
    const double t = b.origin_time + 0.5 * double(r);
    b.step.push_back(std::int64_t(r));
    b.time.push_back(t);
    for (std::size_t m = 0; m < b.columns; ++m) {
      const double x = double(m) + 0.5 + b.frame_velocity * (t - b.origin_time);
      const double v = 0.3 + 0.2 * std::cos(2 * M_PI * (x - 1.5 * (t - b.origin_time)) / 32);
      b.nu.push_back(v);
      b.j.push_back(1.2 * v);  // mean flow 1.2
    }
  }
  return b;
}

}  // namespace

TEST(WavePictures, SpacetimePngOfTheRunHasItsSizeAndTheWavesFrameNeedsAPhaseSpeed) {
  const WaveBandRecord band = synthetic_band();
  WaveAnalysis a;
  a.phase_speed = 1.5, a.phase_speed_err = 0.01, a.mean_flow = std::nan("");
  a.wave_class = WaveClass::travelling;
  // Without the analysis' mean flow the field's own, sum j / sum nu.
  EXPECT_NEAR(band_mean_flow(band, &a), 1.2, 1e-12);
  const auto png = std::filesystem::temp_directory_path() /
                   ("gpf-wave-pictures-" + std::to_string(::getpid()) + ".png");
  write_wave_spacetime(band, a, png, 640, 360);
  const render::Image im = render::read_png(png);
  EXPECT_EQ(im.width, 640);
  EXPECT_EQ(im.height, 360);
  std::filesystem::remove(png);

  const render::PlotSpec wave = wave_spacetime_spec(band, &a, SpacetimeFrame::wave, "run", 360);
  EXPECT_NE(wave.title.find("waves' frame"), std::string::npos) << wave.title;
  EXPECT_EQ(wave.title.rfind("run \u2014 ", 0), 0u) << wave.title;
  WaveAnalysis none;
  none.phase_speed = std::nan("");
  EXPECT_THROW(wave_spacetime_spec(band, &none, SpacetimeFrame::wave, "", 360),
               std::invalid_argument);
  EXPECT_THROW(wave_spacetime_spec(band, nullptr, SpacetimeFrame::wave, "", 360),
               std::invalid_argument);
  // Lab and mean-flow diagrams need no analysis (then no line).
  EXPECT_TRUE(wave_spacetime_spec(band, nullptr, SpacetimeFrame::lab, "", 360).series.empty());
  EXPECT_EQ(parse_spacetime_frame("wave"), SpacetimeFrame::wave);
  EXPECT_THROW(parse_spacetime_frame("waves"), std::invalid_argument);
  // A band whose verdict is not a travelling wave gets no phase-speed line, nor a waves' frame.
  WaveAnalysis structure = a;
  structure.wave_class = WaveClass::structure;
  EXPECT_TRUE(
      wave_spacetime_spec(band, &structure, SpacetimeFrame::mean_flow, "", 360).series.empty());
  EXPECT_FALSE(wave_spacetime_spec(band, &a, SpacetimeFrame::mean_flow, "", 360).series.empty());
  EXPECT_THROW(wave_spacetime_spec(band, &structure, SpacetimeFrame::wave, "", 360),
               std::invalid_argument);
}

// The measured frame X(t) follows each row's own mean flow: for a flow of constant speed it is
// the mean-flow frame (up to the sums' round-off); for one that speeds up, a pattern carried by
// the flow stands still in it where the mean-flow frame shears it.
TEST(WavePictures, MeasuredFrameFollowsAFlowThatSpeedsUp) {
  const WaveBandRecord steady = synthetic_band();
  const auto values = [](const WaveBandRecord& b, SpacetimeFrame frame) {
    return wave_spacetime_spec(b, nullptr, frame, "", 360).image->values;
  };
  const std::vector<double> m = values(steady, SpacetimeFrame::measured),
                            u = values(steady, SpacetimeFrame::mean_flow);
  ASSERT_EQ(m.size(), u.size());
  double worst = 0;
  for (std::size_t i = 0; i < m.size(); ++i) worst = std::max(worst, std::fabs(m[i] - u[i]));
  EXPECT_LT(worst, 1e-9);
  // A bump carried at U(t) = 1 + 0.4 t (lab), sampled in columns moving at 1: X(t) = t + 0.2 t^2.
  WaveBandRecord b = steady;
  b.nu.clear(), b.j.clear();
  for (std::size_t r = 0; r < b.rows; ++r) {
    const double s = 0.5 * double(r);    // time since the origin
    const double at = 16 + 0.2 * s * s;  // the bump's place in the columns' frame
    for (std::size_t c = 0; c < b.columns; ++c) {
      const double dx = std::remainder(double(c) + 0.5 - at, 32.0);
      const double v = 0.2 + 0.5 * std::exp(-dx * dx / 4);
      b.nu.push_back(v);
      b.j.push_back((1 + 0.4 * s) * v);
    }
  }
  const auto peak_spread = [&](const std::vector<double>& field) {
    double lo = 1e9, hi = -1e9;
    for (std::size_t r = 0; r < b.rows; ++r) {
      const auto row = field.begin() + std::ptrdiff_t(r * b.columns);
      const double p = double(std::max_element(row, row + std::ptrdiff_t(b.columns)) - row);
      lo = std::min(lo, p), hi = std::max(hi, p);
    }
    return hi - lo;
  };
  // In the frame of the mean speed (1 + 0.4 x 5.75 over the rows) the bump runs 0.2 s^2 - 2.3 s,
  // back by 6.6 columns and forth again; in the measured frame it stays within a column or two
  // (the trapezoids and the interpolation).
  EXPECT_LE(peak_spread(values(b, SpacetimeFrame::measured)), 2);
  EXPECT_GE(peak_spread(values(b, SpacetimeFrame::mean_flow)), 5);
}

// render.spacetime_range colours DIR/spacetime.png drawn from the field, as it does the frames'
// diagram: a range far above every value paints the field in viridis' lowest colour, where the
// percentiles spread it over the whole map, so the two pictures differ.
TEST(WavePictures, SpacetimePngHonoursTheScenesColourRange) {
  EXPECT_EQ(spacetime_colour_range(camera_scene("spacetime_range = [0.0, 0.8]\n")),
            std::optional(std::pair(0.0, 0.8)));
  EXPECT_FALSE(spacetime_colour_range(camera_scene("spacetime_range = \"auto\"\n")));
  const WaveBandRecord band = synthetic_band();
  WaveAnalysis a;
  a.phase_speed = std::nan(""), a.mean_flow = 1.2;
  const auto dir = std::filesystem::temp_directory_path();
  const auto fixed = dir / ("gpf-wave-range-" + std::to_string(::getpid()) + ".png");
  const auto percentiles = dir / ("gpf-wave-auto-" + std::to_string(::getpid()) + ".png");
  write_wave_spacetime(band, a, fixed, 320, 180, std::pair(50.0, 60.0));
  write_wave_spacetime(band, a, percentiles, 320, 180);
  const render::Image f = render::read_png(fixed), p = render::read_png(percentiles);
  ASSERT_EQ(f.rgba.size(), p.rgba.size());
  EXPECT_NE(f.rgba, p.rgba);
  std::filesystem::remove(fixed);
  std::filesystem::remove(percentiles);
}

}  // namespace gpf
