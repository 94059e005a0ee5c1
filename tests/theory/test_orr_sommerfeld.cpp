// The eigenvalue machinery on plane Poiseuille flow: Orszag's critical Reynolds number
// (J. Fluid Mech. 50, 689, 1971), Re_c = 5772.22 at alpha_c = 1.02056.
#include <gtest/gtest.h>

#include "theory/orr_sommerfeld.hpp"

using namespace gpf::theory;

TEST(OrrSommerfeld, GrowthRateChangesSignAcrossTheCriticalReynoldsNumber) {
  // 80 intervals resolve the leading eigenvalue to about 1e-8 (Trefethen's program 40 uses
  // 100); the growth rates here are of order 1e-4, far above that.
  const OrrSommerfeldResult below = orr_sommerfeld(5700, 1.02056, 80);
  const OrrSommerfeldResult above = orr_sommerfeld(5850, 1.02056, 80);
  EXPECT_LT(below.growth_rate, 0);
  EXPECT_GT(above.growth_rate, 0);
  // The critical mode is the Tollmien-Schlichting wave with phase speed 0.26400 (Orszag).
  EXPECT_NEAR(above.phase_speed, 0.264, 2e-3);
}

TEST(OrrSommerfeld, NeutralReynoldsNumberAtTheCriticalWavenumber) {
  // At alpha_c the neutral curve has its minimum, so the neutral Re there is Re_c itself.
  const double re = orr_sommerfeld_neutral_re(1.02056, 5000, 6500, 80, 1e-5);
  EXPECT_NEAR(re, 5772.22, 0.001 * 5772.22);
}

TEST(OrrSommerfeld, LowReynoldsNumberIsStable) {
  // At Re = 1000 every mode decays; the slowest decays at a rate of order 1e-2 or more.
  EXPECT_LT(orr_sommerfeld(1000, 1.0, 60).growth_rate, -1e-3);
}
