// The density-wave field in real and synthetic flows: the sampling rule, waves told from their
// elastic control, agreement with an independent analysis of the trajectory, and a field that
// leaves every other output as it was.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <complex>
#include <cstring>
#include <filesystem>
#include <numbers>
#include <random>

#include "h5md/h5md_reader.hpp"
#include "run/progress.hpp"
#include "run/run_job.hpp"
#include "run/wave_output.hpp"
#include "scene/scene.hpp"
#include "stats/wave_analysis.hpp"
#include "stats/wave_field.hpp"

namespace gpf {
namespace {

std::filesystem::path fresh_dir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("gpf-waves-" + std::to_string(::getpid()) + "-" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

// A pattern of wavelength 5 d (the shortest the analysis considers, where aliasing comes first)
// carried at 500 sqrt(g d) through the lab: sampled at the interval the rule gives, its phase
// speed comes back; sampled three times as far apart, a column-sized pattern moves 3 columns a
// sample, its phase advances by more than pi between samples, and the speed is wrong.
TEST(Waves, SamplingRuleKeepsAFastFlowUnaliased) {
  constexpr double L = 100, W = 10, c = 500, lambda = 5;
  constexpr int bins = 10;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<DiskState> at_rest;
  while (at_rest.size() < 3000) {  // density 1 + 0.8 cos(2 pi x / lambda), by rejection
    const double x = L * u(rng);
    if (u(rng) * 1.8 < 1 + 0.8 * std::cos(2 * std::numbers::pi * x / lambda))
      at_rest.push_back({x, 0.5 + (W - 1) * u(rng), c, 0});
  }
  std::vector<double> y, vx;
  for (const DiskState& d : at_rest) y.push_back(d.y), vx.push_back(d.vx);
  const double dx = 1;
  const double dt = wave_sampling_interval(y, vx, W, bins, {}, dx, 0);
  ASSERT_NEAR(dt, dx / c, 1e-15);  // all disks at c, no spread: one column per sample

  const auto phase_speed = [&](double every) {
    WaveFieldConfig cfg;
    cfg.length = L, cfg.width = W, cfg.bins = bins, cfg.settings.column_width = dx,
    cfg.every = every;
    WaveField field(cfg);
    std::vector<DiskState> now = at_rest;
    for (int r = 0; r < 512; ++r) {
      const double t = r * every;
      for (std::size_t i = 0; i < now.size(); ++i) now[i].x = std::fmod(at_rest[i].x + c * t, L);
      field.sample(t, now);
    }
    const auto bands = wave_bands(field, {every, true});
    WaveAnalysisOptions o;
    o.lambda_min = lambda;
    const WaveAnalysis a = analyse_band(bands[0], o);
    EXPECT_NEAR(a.wavelength, lambda, 1e-9);
    return a.phase_speed;
  };
  // The columns sample a translating pattern with a small, shift-dependent error of the disk
  // profile's aliased harmonics: 1 % of c is far above it and far below the aliased error.
  EXPECT_NEAR(phase_speed(dt), c, 0.01 * c);
  EXPECT_GT(std::fabs(phase_speed(3 * dt) - c), 0.2 * c);
}

// The dilute channel of the density-wave study, reduced: L = 253 d, 3000 + 1000 collisions per
// particle (a few seconds). At e_n = 0.8 slugs form and travel; at e_n = 0.99 they do not.
Scene channel(double e_n, bool waves, int particles = 2000) {
  const std::string text =
      "name = \"waves\"\n[system]\nparticles = " + std::to_string(particles) +
      "\nwidth = 31\narea_fraction = 0.2\nseed = 3\n[collisions]\ne_n = " + std::to_string(e_n) +
      "\nbeta_w = 0.9\n[run]\nwarmup = 3000\nsample = 1000\n[output]\n"
      "trajectory_every = 0.1\ncheckpoint_every = 0\n[waves]\nenabled = " +
      (waves ? "true" : "false") + "\n";
  return parse_scene(text, "waves.toml");
}

std::filesystem::path run(const Scene& scene, const std::string& name) {
  const auto dir = fresh_dir(name);
  Progress quiet(false);
  RunJob(scene, dir, "test").run(quiet, true);
  return dir / "run.h5";
}

// The phase speed of the longest mode from the stored trajectory alone: disk centres counted in
// 1 d columns of the lab frame (no area split, no moving frame, the trajectory's own clock), the
// mode's complex amplitude per frame, its unwrapped phase fitted by a line.
double trajectory_phase_speed(const std::filesystem::path& run_h5) {
  const H5mdReader r(run_h5);
  const double L = r.header().length;
  const double k = 2 * std::numbers::pi / L;
  std::vector<double> t, phase;
  Snapshot s;
  for (std::size_t f = 0; f < r.frames(); ++f) {
    r.read_frame(f, s);
    if (s.time < r.read("run/warmup_time").values[0]) continue;  // sampling only
    std::complex<double> a = 0;
    for (double x : s.x) a += std::polar(1.0, -k * (std::floor(x) + 0.5));
    double p = std::arg(a);
    if (!phase.empty())
      p += 2 * std::numbers::pi * std::round((phase.back() - p) / (2 * std::numbers::pi));
    t.push_back(s.time), phase.push_back(p);
  }
  const double n = double(t.size());
  double st = 0, sp = 0, stt = 0, stp = 0;
  for (std::size_t i = 0; i < t.size(); ++i)
    st += t[i], sp += phase[i], stt += t[i] * t[i], stp += t[i] * phase[i];
  const double slope = (n * stp - st * sp) / (n * stt - st * st);
  return -slope / k;
}

double analysis_value(const std::filesystem::path& run_h5, const std::string& name) {
  return H5mdReader(run_h5).read("waves/band_0/analysis/" + name).values[0];
}

// The criterion, fixed before the runs: uncorrelated disks give S / S_noise = 1 within its noise
// and excluded volume pushes it below 1, so an elastic channel stays below 3; travelling slugs
// put tens to hundreds of times the noise level into the longest modes, so above 20 is a wave.
TEST(Waves, DissipativeChannelHasWavesItsElasticControlNone) {
  const auto wavy = run(channel(0.8, true), "wavy");
  const auto elastic = run(channel(0.99, true), "elastic");
  EXPECT_GT(analysis_value(wavy, "S_max_over_noise"), 20);
  EXPECT_LT(analysis_value(elastic, "S_max_over_noise"), 3);
  // The same wave seen by an independent analysis of the trajectory: the field's phase speed
  // (error ~0.2 over 8 blocks) and the trajectory's (centres instead of areas, lab columns, 0.1
  // apart) agree within 3 % of the speed, which is several times either estimate's scatter.
  const double c = analysis_value(wavy, "phase_speed");
  EXPECT_NEAR(trajectory_phase_speed(wavy), c, 0.03 * c);
  // The slugs travel faster than the mean flow (they are carried by the fast centre).
  EXPECT_GT(c, analysis_value(wavy, "mean_flow"));
  // The verdicts of docs/model.md: the waves keep their phase over a block (measured 0.999:
  // they cross the channel in it without changing shape), the elastic fluid's longest modes
  // lose theirs (measured 0.01-0.03, noise level). 0.9 and 0.5 sit far from both.
  EXPECT_EQ(analysis_value(wavy, "class"), double(int(WaveClass::travelling)));
  EXPECT_GT(analysis_value(wavy, "coherence"), 0.9);
  EXPECT_EQ(analysis_value(elastic, "class"), double(int(WaveClass::none)));
  EXPECT_LT(analysis_value(elastic, "coherence"), 0.5);
}

// The field reads the disks without bringing them to a common time: statistics and trajectory
// of a run with [waves] are those of the same run without it, to the bit.
TEST(Waves, FieldLeavesEveryOtherOutputBitIdentical) {
  const auto with = run(channel(0.8, true, 400), "with");
  const auto without = run(channel(0.8, false, 400), "without");
  const H5mdReader a(with), b(without);
  for (const char* path : {"profiles/Ux", "profiles/T", "profiles/nu", "momentum_balance"})
    EXPECT_TRUE(same_bits(a.read(path).values, b.read(path).values)) << path;
  ASSERT_EQ(a.frames(), b.frames());
  Snapshot sa, sb;
  a.read_frame(a.frames() - 1, sa);
  b.read_frame(b.frames() - 1, sb);
  EXPECT_TRUE(same_bits(sa.x, sb.x));
  EXPECT_TRUE(same_bits(sa.vy, sb.vy));
  EXPECT_FALSE(read_wave_field(a).empty());
  EXPECT_TRUE(read_wave_field(b).empty());
}

}  // namespace
}  // namespace gpf
