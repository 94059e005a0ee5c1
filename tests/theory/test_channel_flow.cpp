// The steady channel-flow solver: the exact integral balances of the continuous problem hold
// for the discrete solution, and limits derivable by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "theory/channel_flow.hpp"

using namespace gpf::theory;

namespace {

ChannelFlowParams dense() {
  ChannelFlowParams p;
  p.width = 31, p.area_fraction = 0.3, p.e_n = 0.95, p.e_w = 0.95, p.beta_w = 0.9;
  return p;
}

}  // namespace

TEST(ChannelFlow, SolvesAndSatisfiesTheIntegralBalances) {
  const ChannelFlowSolution s = solve_channel_flow(dense());
  const ChannelFlowParams& p = s.params;
  // Mass: the mean area fraction is imposed through Clenshaw-Curtis quadrature, exact for the
  // degree-N interpolant, so it holds to the solver's tolerance.
  EXPECT_NEAR(s.mean_area_fraction, p.area_fraction, 1e-9);
  // Momentum: integrating d(sigma_xy)/dy + rho g = 0 over the width, the two walls carry the
  // weight rho_mean W g. The collocation equations hold at the interior points only, so the
  // integral balance holds to the truncation error of the degree-64 interpolant, far below
  // 1e-6 of the weight for these smooth profiles (it drops with N: see the resolution test).
  const double weight = 4 * p.area_fraction / std::numbers::pi * p.width * p.gravity;
  EXPECT_NEAR(s.weight, weight, 1e-9 * weight);
  EXPECT_NEAR(s.wall_shear[0] + s.wall_shear[1], weight, 1e-6 * weight);
  // Energy: the work of gravity is lost in disk collisions and at the walls.
  const double losses = s.bulk_dissipation + s.wall_dissipation[0] + s.wall_dissipation[1];
  EXPECT_NEAR(s.gravity_work, losses, 1e-6 * s.gravity_work);
  // Symmetric about the centreline, as nothing in the equations tells the walls apart.
  const int n = s.grid.n;
  for (int i = 0; i <= n; ++i) {
    EXPECT_NEAR(s.velocity[i], s.velocity[n - i], 1e-7 * s.velocity.maxCoeff());
    EXPECT_NEAR(s.nu[i], s.nu[n - i], 1e-8);
  }
  // Uniform normal stress, positive profiles, fastest at the centre.
  EXPECT_LT((s.pressure.array() - s.normal_stress).abs().maxCoeff(), 1e-9 * s.normal_stress);
  EXPECT_GT(s.temperature.minCoeff(), 0);
  EXPECT_NEAR(s.grid.value_at(s.velocity, p.width / 2), s.velocity.maxCoeff(),
              1e-3 * s.velocity.maxCoeff());
  EXPECT_GT(s.velocity.maxCoeff(), s.slip_velocity[0]);
  EXPECT_GT(s.slip_velocity[0], 0);
}

TEST(ChannelFlow, BalancesConvergeWithResolution) {
  // The momentum balance's defect is truncation error: it must shrink as the grid is refined.
  ChannelFlowParams p = dense();
  double previous = 0;
  for (int n : {16, 48}) {
    p.points = n;
    const ChannelFlowSolution s = solve_channel_flow(p);
    const double defect = std::abs(s.wall_shear[0] + s.wall_shear[1] - s.weight) / s.weight;
    if (n > 16) {
      EXPECT_LT(defect, previous);
    }
    previous = defect;
  }
}

TEST(ChannelFlow, DiluteElasticLimitIsASlipParabolaOfTheDiluteViscosity) {
  // Dilute (nu -> 0), elastic disks: g0 -> 1 and no collisional loss, so only the walls take
  // energy; with a wide channel the temperature is nearly uniform and U(y) is the parabola
  // U = U_slip + rho g y (W - y) / (2 mu0), mu0 = sqrt(T / pi) / 2. Collisional corrections are
  // of order nu = 1e-3 and the temperature varies by a few parts in a thousand, so the centre
  // rise must match the parabola to 2 %.
  ChannelFlowParams p;
  p.width = 20, p.area_fraction = 1e-3, p.e_n = 1, p.e_w = 1, p.beta_w = 0.5;
  const ChannelFlowSolution s = solve_channel_flow(p);
  const double t = s.grid.value_at(s.temperature, p.width / 2);
  const double mu0 = std::sqrt(t / std::numbers::pi) / 2;
  const double rho = 4 * p.area_fraction / std::numbers::pi;
  const double rise = s.grid.value_at(s.velocity, p.width / 2) - s.slip_velocity[0];
  EXPECT_NEAR(rise, rho * p.gravity * p.width * p.width / (8 * mu0), 0.02 * rise);
  EXPECT_NEAR(s.bulk_dissipation, 0.0, 1e-12);
}

TEST(ChannelFlow, RejectsFrictionlessWalls) {
  ChannelFlowParams p = dense();
  p.beta_w = 1;
  EXPECT_THROW(solve_channel_flow(p), TheoryError);
}

TEST(ChannelFlow, ContinuationReachesTheDenseInelasticChannel) {
  // The paper's dense case at e_n = 0.8 (scenes/plug-formation.toml): Newton from a uniform state
  // fails, continuation in e_n from 0.99 finds it. The balances then hold as for a direct solve,
  // to the truncation error of g0's kink at nu = 0.69 (measured 3e-7 at N = 64), and the centre
  // packs towards, never beyond, close packing.
  ChannelFlowParams p;
  p.width = 31, p.area_fraction = 0.56, p.e_n = 0.8, p.e_w = 0.8, p.beta_w = 0.9;
  const ChannelFlowSolution s = solve_channel_flow(p);
  EXPECT_EQ(s.continuation, "e_n");
  EXPECT_GT(s.continuation_steps, 0);
  EXPECT_NEAR(s.wall_shear[0] + s.wall_shear[1], s.weight, 1e-5 * s.weight);
  const double losses = s.bulk_dissipation + s.wall_dissipation[0] + s.wall_dissipation[1];
  EXPECT_NEAR(s.gravity_work, losses, 1e-5 * s.gravity_work);
  EXPECT_NEAR(s.mean_area_fraction, 0.56, 1e-9);
  EXPECT_GT(s.nu.maxCoeff(), 0.85);
  EXPECT_LT(s.nu.maxCoeff(), 0.9069);
}
