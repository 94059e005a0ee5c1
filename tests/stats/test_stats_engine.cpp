// ChannelStatistics and TimeSeries on real engine runs: the steady-state balances of a channel
// and the contact value of the pair correlation of an elastic hard-disk fluid.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "engine/simulation.hpp"
#include "stats/channel_statistics.hpp"
#include "stats/time_series.hpp"
#include "stats_test_support.hpp"

namespace gpf {
namespace {

using namespace stats_test;

bool verbose() {
  return std::getenv("GPF_TEST_VERBOSE") != nullptr;
}

double g0_henderson(double nu) {
  return (1 - 7 * nu / 16) / ((1 - nu) * (1 - nu));
}

// N = 300, W = 12 d, nu = 0.3 (L = 65 d), e_n = e_w = 0.9, beta_w = 0.5, g = 1: the engine's own
// channel test case. From a Maxwellian start at rest the flow settles (U ~ 8.7) by t ~ 30.
EngineConfig rough_channel() {
  EngineConfig c;
  c.particles = 300;
  c.width = 12;
  c.length = 300 * kPi / (4 * 0.3 * 12);
  c.gravity = 1;
  c.e_n = c.e_w = 0.9;
  c.beta_w = 0.5;
  c.seed = 7;
  return c;
}

TEST(StatsEngine, ChannelMomentumAndEnergyBalance) {
  const EngineConfig c = rough_channel();
  Simulation sim(c);
  TimeSeries ts(c);
  StatsConfig sc;
  ChannelStatistics st(sc, c);
  sim.set_observer(&st);
  Snapshot s;
  constexpr double kDt = 0.25, kWarmup = 100, kRun = 600;
  int step = 0;
  for (; step * kDt < kWarmup; ++step) {
    sim.advance_to(step * kDt);
    sim.snapshot(s);
    ts.sample(s, sim.counters());
  }
  st.begin(sim.time());
  for (; step * kDt <= kWarmup + kRun; ++step) {
    sim.advance_to(step * kDt);
    sim.snapshot(s);
    ts.sample(s, sim.counters());
    st.sample(s);
  }
  const Results r(st.results());
  const double mb = r("momentum_balance"), mb_err = r("momentum_balance_err");
  const double eb = r("energy_balance"), eb_err = r("energy_balance_err");
  if (verbose())
    std::printf("momentum %.4f +- %.4f, energy %.4f +- %.4f, U %.3f, Z %.3f, rate %.2f\n", mb,
                mb_err, eb, eb_err, r("mean_flow_rate"), r("pressure_Z"), r("collision_rate"));
  // Steady state: both exactly 1 up to the change of stored momentum / energy over the window
  // (~2e-4 here) and noise, which the block errors measure. 3.5 sigma, and the errors must be
  // small enough that the check means something (1e-3 .. 3e-2 for 600 time units of ~20 blocks
  // of ~30 correlation times each).
  EXPECT_NEAR(mb, 1, 3.5 * mb_err);
  EXPECT_NEAR(eb, 1, 3.5 * eb_err);
  EXPECT_GT(mb_err, 1e-4);
  EXPECT_LT(mb_err, 0.03);
  EXPECT_GT(eb_err, 1e-4);
  EXPECT_LT(eb_err, 0.03);
  // The two walls share the load symmetrically (same wall rule): shear stresses equal within
  // their errors, and together N g / L.
  const double lo = r("wall_low/shear_stress"), hi = r("wall_high/shear_stress");
  EXPECT_NEAR(lo, hi,
              4 * std::hypot(r("wall_low/shear_stress_err"), r("wall_high/shear_stress_err")));
  EXPECT_NEAR(lo + hi, c.particles * c.gravity / c.length,
              4 * (r("wall_low/shear_stress_err") + r("wall_high/shear_stress_err")));
  // The flow profile is symmetric and faster in the middle than at the walls.
  EXPECT_GT(r("profiles/Ux", 9), r("profiles/Ux", 0));
  // Local momentum balance across y (exact in the steady state, no model): the x-momentum flux
  // P_yx(y) = (kinetic xy + collisional yx) changes sign at the centre line, antisymmetric.
  const double p0 = r("profiles/stress_kinetic_xy", 0) + r("profiles/stress_collisional_yx", 0);
  const double p17 = r("profiles/stress_kinetic_xy", 17) + r("profiles/stress_collisional_yx", 17);
  if (verbose()) std::printf("P_yx bin 0 %.4f, bin 17 %.4f, wall shear %.4f\n", p0, p17, lo);
  EXPECT_LT(p0, 0);
  EXPECT_GT(p17, 0);
  // The steady-state detector on the whole run (warm-up included): window of 1200 collisions
  // per particle (~200 time units at 6 per time), so that its 10 blocks of 20 time units are
  // longer than the ~10 time units over which U and E fluctuate. The start of the run is not
  // steady (the flow accelerates from rest for ~30 time units), the sampled part is.
  const auto since = ts.steady_since(1200);
  ASSERT_TRUE(since.has_value());
  if (verbose()) std::printf("steady since t = %.1f\n", *since);
  EXPECT_GT(*since, 8);  // Q grows at ~g from rest and first reaches its mean (~8.7) at t ~ 9
  EXPECT_LT(*since, kWarmup);
}

// Periodic elastic hard disks at nu = 0.4: the contact value of g from narrow strips against
// Henderson's g0 = 2.292, and Z from the virial against Henderson's EOS.
TEST(StatsEngine, ElasticFluidContactValueMatchesHenderson) {
  EngineConfig c;
  c.particles = 400;
  constexpr double kNu = 0.4;
  c.length = c.width = std::sqrt(c.particles * kPi / (4 * kNu));  // 28.0 d
  c.boundary_y = BoundaryY::periodic;
  c.gravity = 0;
  c.e_n = c.e_w = 1;
  c.beta_w = 1;
  c.tc = 0;
  c.seed = 3;
  Simulation sim(c);
  sim.advance_collisions(50 * c.particles / 2);  // melt the lattice start: 50 collisions each
  // Strips of height h = W / 112 = 0.25 d. In a strip, a pair at separation dx along x has
  // r = sqrt(dx^2 + s^2), s the y-offset, with a triangular density on |s| < h, so
  // g_strip(dx) = g(dx) + g'(dx) <s^2> / (2 dx) + ..., <s^2> = h^2 / 6: at contact the strip
  // value is low by g' h^2 / 12 (~1.3 % here), which the fit below corrects for to first order.
  StatsConfig sc;
  sc.bins = 112;
  sc.pair_range = 1.6;
  sc.pair_resolution = 0.05;
  sc.mean = FluctuationMean::bin_time_averaged;
  ChannelStatistics st(sc, c);
  sim.set_observer(&st);
  st.begin(sim.time());
  Snapshot s;
  // ~4 collisions per particle per unit time: samples 0.5 apart are ~2 collisions apart.
  const double t0 = sim.time();
  for (int k = 1; k <= 4000; ++k) {
    sim.advance_to(t0 + 0.5 * k);
    sim.snapshot(s);
    st.sample(s);
  }
  const Results r(st.results());
  const auto& gv = r.at("pair_correlation/g").values;
  const auto& dx = r.at("pair_correlation/dx").values;
  const int nd = st.pair_bins();
  // Average over all strips (homogeneous fluid), then a straight line through the first four
  // dx bins beyond contact, [1.00, 1.20), extrapolated to dx = 1.
  std::vector<double> g(nd, 0.0);
  for (int b = 0; b < sc.bins; ++b)
    for (int k = 0; k < nd; ++k) g[k] += gv[b * nd + k] / sc.bins;
  const int first = 20;  // bin [1.00, 1.05)
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (int k = first; k < first + 4; ++k) {
    sx += dx[k], sy += g[k], sxx += dx[k] * dx[k], sxy += dx[k] * g[k];
  }
  const double slope = (4 * sxy - sx * sy) / (4 * sxx - sx * sx);
  const double at_contact = (sy - slope * sx) / 4 + slope * 1.0;
  const double h = c.width / sc.bins;
  const double corrected = at_contact - slope * h * h / 12;
  // Counts: ~4000 samples x ~6 pairs per dx bin and sample: ~2.4e4 per bin, 0.7 % each; the
  // extrapolation doubles it and consecutive samples are correlated (~2 collisions apart):
  // ~2 % statistical. Henderson is within 0.3 % of the exact g0 at nu = 0.4 (Luding 2001), and
  // linear extrapolation of a convex g(r) over 0.2 d underestimates by < 1 %: tolerance 4 %.
  const double g0 = g0_henderson(kNu);
  if (verbose())
    std::printf("g(1+) = %.4f (strip %.4f, slope %.3f), Henderson %.4f; g[19] = %.3f; Z %.4f\n",
                corrected, at_contact, slope, g0, g[19], r("pressure_Z"));
  EXPECT_NEAR(corrected, g0, 0.04 * g0);
  // No overlaps: in a strip of height h a pair needs dx >= sqrt(1 - h^2) = 0.968.
  for (int k = 0; k < 19; ++k) EXPECT_EQ(g[k], 0) << k;
  EXPECT_GT(g[19], 0);
  // The virial route (independent of the pair counting): Z = 1 + 2 nu g0 = 2.833, measured to
  // ~0.5 % over 8e5 collisions; 2 % leaves room for Henderson's 0.3 % and finite N.
  const double z = (1 + kNu * kNu / 8) / ((1 - kNu) * (1 - kNu));
  EXPECT_NEAR(r("pressure_Z"), z, 0.02 * z);
  // The measured Knudsen number: in equilibrium the collision rate is exactly Enskog's
  // 2 sqrt(pi) n g(1+) sqrt(T), so l_f = sqrt(pi T / 2) / rate is the formula's
  // pi / (8 sqrt2 nu g0) up to Henderson's 0.3 % in g0 and the 0.7 % of the counting above: 2 %.
  // Averaged over the strips, each with ~2e4 collisions.
  const auto& kn = r.at("profiles/Kn").values;
  const auto& kn_enskog = r.at("profiles/Kn_enskog").values;
  double measured = 0, formula = 0;
  for (int b = 0; b < sc.bins; ++b) measured += kn[b] / sc.bins, formula += kn_enskog[b] / sc.bins;
  if (verbose()) {
    double rate = 0;
    for (int b = 0; b < sc.bins; ++b) rate += r.at("profiles/collision_rate").values[b] / sc.bins;
    std::printf("Kn measured %.5f, Enskog %.5f; collision rate %.4f (system %.4f)\n", measured,
                formula, rate, r("collision_rate"));
  }
  EXPECT_NEAR(measured, formula, 0.02 * formula);
  EXPECT_NEAR(r("pressure_Z"), z, 4 * r("pressure_Z_err") + 0.01 * z);
}

}  // namespace
}  // namespace gpf
