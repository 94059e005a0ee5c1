#pragma once
// Chebyshev collocation on the Gauss-Lobatto points: nodes, the differentiation matrix, the
// Clenshaw-Curtis quadrature weights and interpolation, on [-1, 1] or mapped onto [0, W].
#include <Eigen/Dense>

namespace gpf::theory {

// The N + 1 points x_j = cos(pi j / N), j = 0..N, from +1 down to -1.
Eigen::VectorXd chebyshev_nodes(int n);

// D with (D f)_i = f'(x_i) exact for every polynomial f of degree <= N (Trefethen, Spectral
// Methods in MATLAB, 2000, program cheb); the diagonal is minus the sum of the row's other
// entries, which keeps D applied to a constant at zero to round-off.
Eigen::MatrixXd chebyshev_derivative(int n);

// Clenshaw-Curtis weights: sum_j w_j f(x_j) = integral of f over [-1, 1], exact for degree <= N.
Eigen::VectorXd clenshaw_curtis_weights(int n);

// The value at x in [-1, 1] of the polynomial through (x_j, f_j): barycentric formula for the
// Chebyshev-Lobatto points (stable, O(N)).
double chebyshev_interpolate(const Eigen::VectorXd& f, double x);

// The same grid on the channel y in [0, W], y_j = W (1 - x_j) / 2: y_0 = 0 at the lower wall,
// y_N = W at the upper one.
struct ChannelGrid {
  int n = 0;                // N: N + 1 points
  double width = 0;         // W
  Eigen::VectorXd y;        // the points, increasing
  Eigen::MatrixXd d;        // d/dy
  Eigen::VectorXd weights;  // integral over [0, W]
  Eigen::VectorXd x;        // the underlying x_j
  double value_at(const Eigen::VectorXd& f, double y_at) const;
  // The mean of the interpolating polynomial over [y0, y1] (Gauss-Legendre, exact to round-off
  // for the degree N polynomial with 64 points when N <= 127).
  double mean_over(const Eigen::VectorXd& f, double y0, double y1) const;
};

ChannelGrid channel_grid(int n, double width);

}  // namespace gpf::theory
