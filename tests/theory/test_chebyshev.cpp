// Chebyshev collocation: derivative and quadrature exact for polynomials up to the grid's degree.
#include <gtest/gtest.h>

#include <cmath>

#include "theory/chebyshev.hpp"

using namespace gpf::theory;

namespace {

// 1 + 3y - 2y^2 + 0.5y^5 on the channel [0, W]: degree 5 <= N.
double poly(double y) {
  return 1 + 3 * y - 2 * y * y + 0.5 * std::pow(y, 5);
}
double dpoly(double y) {
  return 3 - 4 * y + 2.5 * std::pow(y, 4);
}

}  // namespace

TEST(Chebyshev, DerivativeOfAPolynomialIsExact) {
  const ChannelGrid g = channel_grid(12, 2.0);
  Eigen::VectorXd f(g.n + 1), exact(g.n + 1);
  for (int i = 0; i <= g.n; ++i) f[i] = poly(g.y[i]), exact[i] = dpoly(g.y[i]);
  const Eigen::VectorXd df = g.d * f;
  // Round-off of a 13-point derivative matrix on values of order 20: a few 1e-13.
  EXPECT_LT((df - exact).cwiseAbs().maxCoeff(), 1e-11);
  EXPECT_DOUBLE_EQ(g.y[0], 0.0);
  EXPECT_DOUBLE_EQ(g.y[g.n], 2.0);
}

TEST(Chebyshev, DerivativeOfAnInsufficientDegreeIsNotExact) {
  // Degree 5 on 4 intervals: the collocation derivative must miss, or the test above proves
  // nothing.
  const ChannelGrid g = channel_grid(4, 2.0);
  Eigen::VectorXd f(g.n + 1), exact(g.n + 1);
  for (int i = 0; i <= g.n; ++i) f[i] = poly(g.y[i]), exact[i] = dpoly(g.y[i]);
  EXPECT_GT((g.d * f - exact).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(Chebyshev, QuadratureAndInterpolationAreExact) {
  for (int n : {8, 9}) {  // even and odd N take different branches of the weights
    const ChannelGrid g = channel_grid(n, 3.0);
    Eigen::VectorXd f(g.n + 1);
    for (int i = 0; i <= g.n; ++i) f[i] = poly(g.y[i]);
    // Integral of poly over [0, 3]: 3 + 13.5 - 18 + 0.5 * 3^6 / 6 = 59.25.
    EXPECT_NEAR(g.weights.dot(f), 59.25, 1e-11) << n;
    EXPECT_NEAR(g.value_at(f, 1.234), poly(1.234), 1e-11) << n;
    // Mean over [1, 2]: (F(2) - F(1)) with F the antiderivative.
    auto anti = [](double y) { return y + 1.5 * y * y - 2 * y * y * y / 3 + std::pow(y, 6) / 12; };
    EXPECT_NEAR(g.mean_over(f, 1, 2), anti(2) - anti(1), 1e-11) << n;
  }
}
