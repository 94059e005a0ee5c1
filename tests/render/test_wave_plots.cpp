// Density-wave pictures: a travelling wave shifted into the lab, mean-flow and waves' frames, the
// phase-speed line, the structure factor and spectrum figures with their lines where the
// layout's mapping puts them, and the live nu(x) panel.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "render/output/png_writer.hpp"
#include "render/plot/overlay.hpp"
#include "render/plot/plot_draw.hpp"
#include "render/plot/wave_plots.hpp"

#include "plot_test_support.hpp"

using namespace gpf::render;

namespace {

constexpr double kPi = std::numbers::pi;

using gpf_test::Drawn;

Drawn draw(const PlotSpec& spec, int w = 800, int h = 600) {
  return gpf_test::draw(spec, w, h);
}

bool inside(const Viewport& v, int x, int y) {
  return x >= v.x && x < v.x + v.width && y >= v.y && y < v.y + v.height;
}

// The phase-speed line's red: viridis has no colour with much red and little green.
bool is_red(Rgba8 c) {
  return c.r > 150 && c.g < 90 && c.b < 90;
}

// A narrow bump travelling at lab speed c through columns that move at frame_velocity: the
// stored row at time t is the lab profile seen from the columns' frame.
struct TravellingWave {
  static constexpr int kColumns = 64, kRows = 48;
  static constexpr double kDx = 1, kDt = 0.5, kOrigin = 10, kFrame = 1.0, kSpeed = 2.0;
  static constexpr double kX0 = 20;  // the crest's lab position at the origin time
  std::vector<double> nu;
  TravellingWave() {
    const double L = kColumns * kDx;
    for (int r = 0; r < kRows; ++r) {
      const double t = kOrigin + r * kDt;
      for (int m = 0; m < kColumns; ++m) {
        const double x_lab = (m + 0.5) * kDx + kFrame * (t - kOrigin);
        nu.push_back(0.2 + 0.5 * std::exp(-0.5 * std::pow(wrapped(x_lab - crest(t), L) / 2.0, 2)));
      }
    }
  }
  static double crest(double t) { return kX0 + kSpeed * (t - kOrigin); }
  static double wrapped(double d, double L) { return d - L * std::round(d / L); }
  WaveFieldArrays arrays() const {
    return {kRows, kColumns, nu.data(), kDx, kOrigin, kDt, kFrame, kOrigin};
  }
};

// The pixel column of the brightest colour (viridis' yellow) in an image row inside the box.
int brightest(const Image& im, const Viewport& box, int y) {
  int best = -1, best_x = -1;
  for (int x = box.x + 2; x < box.x + box.width - 2; ++x) {
    const Rgba8 c = im.at(x, y);
    if (is_red(c) || (c.r > 240 && c.g > 240 && c.b > 240)) continue;  // line and casing
    const int v = c.r + c.g;
    if (v > best) best = v, best_x = x;
  }
  return best_x;
}

}  // namespace

TEST(WaveFrames, ShiftingARowKeepsItsMeanAndIsExactForWholeColumns) {
  const TravellingWave w;
  WaveFieldArrays f = w.arrays();
  // The waves' frame: every row the same as the first (linear interpolation of a bump of width
  // 2 columns is off by at most (dx / 2)^2 / 2 of its curvature, 0.5 / 4 * 0.5 / 4 ~ 0.016).
  const std::vector<double> still = field_in_frame(f, TravellingWave::kSpeed);
  for (int r = 0; r < f.rows; ++r) {
    double mean_in = 0, mean_out = 0;
    for (int m = 0; m < f.columns; ++m) {
      EXPECT_NEAR(still[r * f.columns + m], still[m], 0.03) << r << " " << m;
      mean_in += w.nu[r * f.columns + m];
      mean_out += still[r * f.columns + m];
    }
    EXPECT_NEAR(mean_out, mean_in, 1e-12) << r;  // each column's weights sum to one
  }
  // Frame velocity 3 and dt 0.5 from the frame at 1: 1 column per row, exactly.
  const std::vector<double> lab = field_in_frame(f, -1.0);
  for (int r = 0; r < f.rows; ++r)
    for (int m = 0; m < f.columns; ++m)
      EXPECT_EQ(lab[r * f.columns + m], w.nu[r * f.columns + (m - r + 64 * 8) % f.columns]);
}

TEST(WaveFrames, ATravellingWaveIsAnUprightStripeOnlyInTheWavesFrame) {
  const TravellingWave w;
  const WaveFieldArrays f = w.arrays();
  const double L = f.columns * f.dx;
  for (double v : {0.0, 1.5, TravellingWave::kSpeed}) {
    SpacetimeFigure fig;
    fig.velocity = v;
    fig.frame_name = fmt::format("frame {}", v);
    fig.x_label = std::string("x");  // (a temporary: GCC 12 warns falsely on = "x")
    fig.phase_speed = TravellingWave::kSpeed;
    fig.phase_speed_err = 0.01;
    PlotSpec spec = spacetime_plot(f, fig, 600);
    spec.series.clear();  // only the field here; the line is checked below
    const Drawn d = draw(spec);
    const PlotLayout& lay = d.layout;
    int rows_checked = 0;
    for (int y = lay.frame.y + 4; y < lay.frame.y + lay.frame.height - 4; y += 17) {
      const double t = lay.y.from_pixel(y + 0.5);
      // The crest in the frame shown: x' = x_lab - v (t - origin), wrapped into [0, L).
      double want = TravellingWave::crest(t) - v * (t - TravellingWave::kOrigin);
      want -= L * std::floor(want / L);
      const int got = brightest(d.image, lay.frame, y);
      // Rows are 12 px tall, columns 11 px wide: a row's crest is within a column of its line
      // at the row's centre (the row spans dt, in which the crest moves up to 1 column).
      double off = std::fabs(lay.x.from_pixel(got + 0.5) - want);
      off = std::min(off, L - off);
      EXPECT_LT(off, 1.6) << "v = " << v << ", t = " << t;
      ++rows_checked;
    }
    EXPECT_GT(rows_checked, 20);
    if (v == TravellingWave::kSpeed) {
      // Upright: the same pixel column, to one pixel, from the bottom of the box to the top.
      const int bottom = brightest(d.image, lay.frame, lay.frame.y + lay.frame.height - 8);
      for (int y = lay.frame.y + 4; y < lay.frame.y + lay.frame.height - 4; y += 5)
        EXPECT_LE(std::abs(brightest(d.image, lay.frame, y) - bottom), 1) << y;
    }
  }
}

TEST(WaveFrames, ThePhaseSpeedLineHasTheSlopeOfTheFrameAndLandsWhereMapped) {
  const TravellingWave w;
  const WaveFieldArrays f = w.arrays();
  const double L = f.columns * f.dx;
  const double ta = f.t0 - 0.5 * f.dt, tb = f.t0 + (f.rows - 0.5) * f.dt;
  for (double v : {-1.0, 0.0, 1.5, TravellingWave::kSpeed}) {
    SpacetimeFigure fig;
    fig.velocity = v;
    fig.frame_name = fmt::format("line {}", v);
    fig.x_label = std::string("x");
    fig.phase_speed = TravellingWave::kSpeed;
    const std::vector<PhaseLine> line = phase_speed_line(f, fig);
    ASSERT_EQ(line.size(), 1u);
    const PhaseLine& l = line[0];
    EXPECT_NEAR((l.x1 - l.x0) / (l.t1 - l.t0), TravellingWave::kSpeed - v, 1e-12) << v;
    // Within the picture and through its centre.
    EXPECT_GE(std::min(l.x0, l.x1), -1e-9);
    EXPECT_LE(std::max(l.x0, l.x1), L + 1e-9);
    EXPECT_GE(l.t0, ta - 1e-9);
    EXPECT_LE(l.t1, tb + 1e-9);
    EXPECT_NEAR(0.5 * (l.x0 + l.x1), 0.5 * L, 1e-9);
    // From a frame at -1 the line crosses the channel (3 d per time over 24 time units > L = 64)
    // before it reaches the top: side to side; slower, bottom to top.
    if (v == -1.0) {
      EXPECT_NEAR(std::fabs(l.x1 - l.x0), L, 1e-9);
    } else {
      EXPECT_NEAR(l.t1 - l.t0, tb - ta, 1e-9);
    }

    const Drawn d = draw(spacetime_plot(f, fig, 600));
    const PlotLayout& lay = d.layout;
    // Every red pixel in the box (away from the legend) lies on the mapped line, to its half
    // width (1.1 px at this height) plus anti-aliasing and rounding: 3 px.
    int red = 0;
    for (int y = lay.frame.y + 2; y < lay.frame.y + lay.frame.height - 2; ++y)
      for (int x = lay.frame.x + 2; x < lay.frame.x + lay.frame.width - 2; ++x) {
        if (inside(lay.legend, x, y) || !is_red(d.image.at(x, y))) continue;
        ++red;
        const double t = lay.y.from_pixel(y + 0.5);
        const double xl = l.x0 + (t - l.t0) * (l.x1 - l.x0) / (l.t1 - l.t0);
        EXPECT_NEAR(x + 0.5, lay.x.to_pixel(xl), 3.0) << "v = " << v << " at " << x << "," << y;
      }
    // Dashes cover about 60 % of a line at least 1 box height or width long, 2 px wide.
    EXPECT_GT(red, std::min(lay.frame.width, lay.frame.height)) << v;
  }
  SpacetimeFigure none;
  EXPECT_TRUE(phase_speed_line(f, none).empty());  // no phase speed, no line
}

TEST(WavePlots, StructureFactorHasTheNoiseLevelAndTheModeWhereMapped) {
  std::vector<double> k, s;
  const double L = 200;
  for (int n = 1; n <= 100; ++n) {
    k.push_back(2 * kPi * n / L);
    s.push_back(n == 4 ? 50.0 : 0.8 + 0.1 * std::sin(n));
  }
  const PlotSpec spec = structure_plot(k, s, 3, "structure", 600);
  const Drawn d = draw(spec);
  ASSERT_EQ(d.image.width, 800);
  ASSERT_EQ(d.image.height, 600);
  const PlotLayout& lay = d.layout;
  EXPECT_EQ(lay.x.scale, AxisScale::log10);
  EXPECT_EQ(lay.y.scale, AxisScale::log10);
  // The dashed level 1 across the box: grey on its row for a good part of the width.
  const int row = static_cast<int>(lay.y.to_pixel(1.0));
  int grey = 0, n = 0;
  for (int x = lay.frame.x + 5; x < lay.frame.x + lay.frame.width - 5; ++x, ++n) {
    if (inside(lay.legend, x, row)) continue;
    const Rgba8 c = d.image.at(x, row);
    grey += std::abs(c.r - 90) < 40 && std::abs(c.g - 90) < 40 && std::abs(c.b - 90) < 40;
  }
  EXPECT_GT(grey, n / 3);  // dashes: 62 % of the line, less where the data cross it
  // The mode's ring (orange, 18 px across) round the point at wavelength L / 4, S = 50.
  const double cx = lay.x.to_pixel(L / 4), cy = lay.y.to_pixel(50);
  const Rgba8 orange = series_colour(1);
  int ring = 0, elsewhere = 0;
  for (int y = lay.frame.y; y < lay.frame.y + lay.frame.height; ++y)
    for (int x = lay.frame.x; x < lay.frame.x + lay.frame.width; ++x) {
      const Rgba8 c = d.image.at(x, y);
      if (std::abs(c.r - orange.r) > 30 || std::abs(c.g - orange.g) > 30 ||
          std::abs(c.b - orange.b) > 30 || inside(lay.legend, x, y))
        continue;
      (std::hypot(x + 0.5 - cx, y + 0.5 - cy) < 12 ? ring : elsewhere)++;
    }
  EXPECT_GT(ring, 20);
  EXPECT_EQ(elsewhere, 0);
}

TEST(WavePlots, SpectrumIsInTheLabFrameWithTheSpeedLinesWhereMapped) {
  // 16 k, 32 frame frequencies; all power 0.01 but one bin of 100 at k_3, omega_20.
  SpectrumFigure fig;
  const double L = 64, dt = 1;
  for (int n = 1; n <= 16; ++n) fig.k.push_back(2 * kPi * n / L);
  for (int i = 0; i < 32; ++i) fig.omega.push_back(2 * kPi * (i - 16) / (32 * dt));
  fig.power.assign(16 * 32, 0.01);
  fig.power[2 * 32 + 20] = 100;
  fig.frame_velocity = 2;
  fig.phase_speed = 0.5;
  fig.kinematic_speed = -0.5;
  fig.title = "spectrum";
  const PlotSpec spec = spectrum_plot(fig, 600);
  ASSERT_TRUE(spec.image.has_value());
  EXPECT_TRUE(spec.image->log10);
  const Drawn d = draw(spec);
  ASSERT_EQ(d.image.width, 800);
  ASSERT_EQ(d.image.height, 600);
  const PlotLayout& lay = d.layout;
  // The hot bin sits at its lab frequency omega_20 + k_3 frame_velocity, to within half an
  // omega bin (each k column moves by whole bins): the top colour of the map there.
  const double dw = fig.omega[1] - fig.omega[0];
  const double w_lab = fig.omega[20] + fig.k[2] * fig.frame_velocity;
  const Rgba8 top = Colormap::viridis().map8(1, 0, 1);
  const auto is_top = [&](Rgba8 c) {
    return std::abs(c.r - top.r) < 8 && std::abs(c.g - top.g) < 8 && std::abs(c.b - top.b) < 8;
  };
  const int px = static_cast<int>(lay.x.to_pixel(fig.k[2]));
  EXPECT_TRUE(is_top(d.image.at(px, static_cast<int>(lay.y.to_pixel(w_lab)))));
  EXPECT_FALSE(is_top(d.image.at(px, static_cast<int>(lay.y.to_pixel(w_lab + 1.5 * dw)))));
  EXPECT_FALSE(is_top(d.image.at(px, static_cast<int>(lay.y.to_pixel(w_lab - 1.5 * dw)))));
  // The lines omega = c k: red for the phase speed, blue for the kinematic speed, found near
  // the mapped line at most k (dashed: 60 % of it, minus what the legend covers).
  const auto near_line = [&](double c, auto is_colour) {
    int hits = 0, tries = 0;
    for (double kk = 0.05; kk < fig.k.back(); kk += 0.02) {
      const double x = lay.x.to_pixel(kk), y = lay.y.to_pixel(c * kk);
      if (!inside(lay.frame, int(x), int(y)) || inside(lay.legend, int(x), int(y))) continue;
      ++tries;
      bool hit = false;
      for (int dy = -2; dy <= 2 && !hit; ++dy)
        for (int dx = -2; dx <= 2 && !hit; ++dx)
          hit = is_colour(d.image.at(int(x) + dx, int(y) + dy));
      hits += hit;
    }
    return tries > 10 ? double(hits) / tries : 0.0;
  };
  EXPECT_GT(near_line(0.5, is_red), 0.4);
  EXPECT_GT(near_line(-0.5, [](Rgba8 c) { return c.b > 150 && c.r < 80 && c.g < 140; }), 0.4);
  // The colour bar under the axis label.
  EXPECT_GT(lay.colorbar.width, 0);
  EXPECT_GT(lay.colorbar.y, lay.frame.y + lay.frame.height);
}

TEST(WavePanels, NuAlongXIntegratesToTheChannelsAreaFraction) {
  // 400 disks scattered in a 60 x 8 channel with walls; columns of about 1 d.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> ux(0, 60), uy(0.5, 7.5);
  std::vector<double> x, y, v(400, 0.0);
  for (int i = 0; i < 400; ++i) x.push_back(ux(rng)), y.push_back(uy(rng));
  const FrameState s{2.0, 60, 8, true, x, y, v, v};
  const double nu = 400 * kPi / 4 / (60 * 8);
  for (double offset : {0.0, 17.3}) {
    const PlotSpec p = nu_x_spec(s, offset, offset > 0, 300);
    ASSERT_EQ(p.series.size(), 2u);
    const Series& mean = p.series[0];
    const Series& line = p.series[1];
    EXPECT_EQ(mean.line, LineStyle::dashed);
    EXPECT_NEAR(mean.y.front(), nu, 1e-12);
    ASSERT_GE(line.x.size(), 60u);
    EXPECT_DOUBLE_EQ(line.x.front(), 0);
    EXPECT_DOUBLE_EQ(line.x.back(), 60);
    // The trapezoidal integral of the drawn line over [0, L], over L: each disk's area is split
    // exactly among columns, so this is N (pi/4) / (L W) to round-off.
    double integral = 0;
    for (std::size_t i = 1; i < line.x.size(); ++i)
      integral += 0.5 * (line.y[i] + line.y[i - 1]) * (line.x[i] - line.x[i - 1]);
    EXPECT_NEAR(integral / 60, nu, 1e-12) << offset;
  }
}
