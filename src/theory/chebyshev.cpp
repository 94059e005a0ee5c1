#include "theory/chebyshev.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace gpf::theory {

Eigen::VectorXd chebyshev_nodes(int n) {
  if (n < 1) throw std::invalid_argument("chebyshev_nodes: N must be at least 1");
  Eigen::VectorXd x(n + 1);
  // sin form: symmetric to the last bit about 0, unlike cos(pi j / N).
  for (int j = 0; j <= n; ++j) x[j] = std::sin(std::numbers::pi * (n - 2.0 * j) / (2.0 * n));
  return x;
}

Eigen::MatrixXd chebyshev_derivative(int n) {
  const Eigen::VectorXd x = chebyshev_nodes(n);
  Eigen::VectorXd c(n + 1);
  for (int j = 0; j <= n; ++j) c[j] = (j == 0 || j == n ? 2.0 : 1.0) * (j % 2 ? -1.0 : 1.0);
  Eigen::MatrixXd d = Eigen::MatrixXd::Zero(n + 1, n + 1);
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j)
      if (i != j) d(i, j) = (c[i] / c[j]) / (x[i] - x[j]);
  for (int i = 0; i <= n; ++i) d(i, i) = -d.row(i).sum();
  return d;
}

Eigen::VectorXd clenshaw_curtis_weights(int n) {
  // Waldvogel's closed form through the cosine sums (Trefethen, program clencurt).
  Eigen::VectorXd w = Eigen::VectorXd::Zero(n + 1);
  const double pi = std::numbers::pi;
  Eigen::VectorXd v = Eigen::VectorXd::Ones(n - 1 > 0 ? n - 1 : 0);
  if (n % 2 == 0) {
    w[0] = w[n] = 1.0 / (n * n - 1.0);
    for (int k = 1; k < n / 2; ++k)
      for (int i = 1; i < n; ++i) v[i - 1] -= 2 * std::cos(2 * k * pi * i / n) / (4.0 * k * k - 1);
    for (int i = 1; i < n; ++i) v[i - 1] -= std::cos(n * pi * i / n) / (n * n - 1.0);
  } else {
    w[0] = w[n] = 1.0 / (double(n) * n);
    for (int k = 1; k <= (n - 1) / 2; ++k)
      for (int i = 1; i < n; ++i) v[i - 1] -= 2 * std::cos(2 * k * pi * i / n) / (4.0 * k * k - 1);
  }
  for (int i = 1; i < n; ++i) w[i] = 2 * v[i - 1] / n;
  return w;
}

double chebyshev_interpolate(const Eigen::VectorXd& f, double x) {
  const int n = int(f.size()) - 1;
  const Eigen::VectorXd xj = chebyshev_nodes(n);
  double num = 0, den = 0;
  for (int j = 0; j <= n; ++j) {
    const double dx = x - xj[j];
    if (dx == 0) return f[j];
    const double w = (j % 2 ? -1.0 : 1.0) * (j == 0 || j == n ? 0.5 : 1.0) / dx;
    num += w * f[j];
    den += w;
  }
  return num / den;
}

ChannelGrid channel_grid(int n, double width) {
  if (!(width > 0)) throw std::invalid_argument("channel_grid: the width must be positive");
  ChannelGrid g;
  g.n = n;
  g.width = width;
  g.x = chebyshev_nodes(n);
  g.y = width * (1 - g.x.array()) / 2;
  g.d = -(2 / width) * chebyshev_derivative(n);
  g.weights = (width / 2) * clenshaw_curtis_weights(n);
  return g;
}

double ChannelGrid::value_at(const Eigen::VectorXd& f, double y_at) const {
  return chebyshev_interpolate(f, 1 - 2 * y_at / width);
}

double ChannelGrid::mean_over(const Eigen::VectorXd& f, double y0, double y1) const {
  // 64-point Gauss-Legendre from the Golub-Welsch eigenproblem, computed once.
  static const auto rule = [] {
    const int m = 64;
    Eigen::MatrixXd j = Eigen::MatrixXd::Zero(m, m);
    for (int k = 1; k < m; ++k) j(k, k - 1) = j(k - 1, k) = k / std::sqrt(4.0 * k * k - 1);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(j);
    Eigen::MatrixXd r(m, 2);
    r.col(0) = es.eigenvalues();
    r.col(1) = 2 * es.eigenvectors().row(0).transpose().array().square();
    return r;
  }();
  double s = 0;
  for (int k = 0; k < rule.rows(); ++k)
    s += rule(k, 1) * value_at(f, y0 + (y1 - y0) * (rule(k, 0) + 1) / 2);
  return s / 2;
}

}  // namespace gpf::theory
