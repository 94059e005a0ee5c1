// The density-wave pictures of a run: DIR/spacetime.png from a band's field has the frame's
// size; the waves' frame needs a phase speed.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "render/output/png_writer.hpp"
#include "run/wave_pictures.hpp"

namespace gpf {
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
  // Without the analysis' mean flow the field's own, sum j / sum nu.
  EXPECT_NEAR(band_mean_flow(band, &a), 1.2, 1e-12);
  const auto png = std::filesystem::temp_directory_path() /
                   ("gpf-wave-pictures-" + std::to_string(::getpid()) + ".png");
  try {
    write_wave_spacetime(band, a, png, 640, 360);
  } catch (const render::GlError& e) {
    GTEST_SKIP() << e.what();
  }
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
}

}  // namespace gpf
