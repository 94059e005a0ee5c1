#include "theory/stability.hpp"

#include <cmath>
#include <numbers>
#include <vector>

namespace gpf::theory {
namespace {

using Complex = std::complex<double>;

// A field as base value plus perturbation amplitude: v(y) + d(y) exp(i k x). Arithmetic keeps
// the part linear in d, so that evaluating the nonlinear equations on such fields gives the
// base residual in v and the linearised operator applied to d in d.
struct Field {
  Eigen::ArrayXd v;
  Eigen::ArrayXcd d;
};

Field operator+(const Field& a, const Field& b) {
  return {a.v + b.v, a.d + b.d};
}
Field operator-(const Field& a, const Field& b) {
  return {a.v - b.v, a.d - b.d};
}
Field operator-(const Field& a) {
  return {-a.v, -a.d};
}
Field operator*(const Field& a, const Field& b) {
  return {a.v * b.v, a.v.cast<Complex>() * b.d + a.d * b.v.cast<Complex>()};
}
Field operator*(double c, const Field& a) {
  return {c * a.v, c * a.d};
}

struct Operators {
  Eigen::MatrixXd d;
  Eigen::MatrixXcd dc;
  double k;
  Field dx(const Field& f) const { return {Eigen::ArrayXd::Zero(f.v.size()), Complex(0, k) * f.d}; }
  Field dy(const Field& f) const {
    return {(d * f.v.matrix()).array(), (dc * f.d.matrix()).array()};
  }
};

// Value and linearisation of g(nu, T) at every point, the partial derivatives by complex steps.
template <class G>
Field of_state(const Field& nu, const Field& t, G g) {
  const Eigen::Index m = nu.v.size();
  Field out{Eigen::ArrayXd(m), Eigen::ArrayXcd(m)};
  for (Eigen::Index i = 0; i < m; ++i) {
    const double h = 1e-30;
    const Complex a(nu.v[i], 0), b(t.v[i], 0);
    out.v[i] = g(a, b).real();
    const double g_nu = g(a + Complex(0, h), b).imag() / h;
    const double g_t =
        g(a, b + Complex(0, h * std::max(1.0, t.v[i]))).imag() / (h * std::max(1.0, t.v[i]));
    out.d[i] = g_nu * nu.d[i] + g_t * t.d[i];
  }
  return out;
}

// A wall flux's value and linearisation at point i, from the pressure, T and slip there.
template <class G>
Complex wall_linear(const Field& p, const Field& t, const Field& u, Eigen::Index i, G g,
                    double& value) {
  const double h = 1e-30;
  const Complex a(p.v[i]), b(t.v[i]), c(u.v[i]);
  value = g(a, b, c).real();
  const double sp = std::max(1.0, std::abs(p.v[i])), st = std::max(1.0, t.v[i]),
               su = std::max(1.0, std::abs(u.v[i]));
  return g(a + Complex(0, h * sp), b, c).imag() / (h * sp) * p.d[i] +
         g(a, b + Complex(0, h * st), c).imag() / (h * st) * t.d[i] +
         g(a, b, c + Complex(0, h * su)).imag() / (h * su) * u.d[i];
}

// Matrix taking values at the N + 1 Lobatto points to Chebyshev coefficients c_0..c_N.
Eigen::MatrixXd chebyshev_coefficients(int n) {
  Eigen::MatrixXd c(n + 1, n + 1);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const double half = (i == 0 || i == n ? 0.5 : 1.0) * (j == 0 || j == n ? 0.5 : 1.0);
      c(j, i) = 2.0 / n * half * std::cos(std::numbers::pi * j * i / n);
    }
  return c;
}

StabilityMode mode_of(Complex s, Eigen::VectorXcd full, int m, bool resolved) {
  Eigen::Index imax = 0;
  full.cwiseAbs().maxCoeff(&imax);
  full /= full[imax];
  StabilityMode mode;
  mode.s = s;
  mode.nu = full.segment(0, m), mode.ux = full.segment(m, m);
  mode.uy = full.segment(2 * m, m), mode.t = full.segment(3 * m, m);
  mode.resolved = resolved;
  return mode;
}

}  // namespace

BaseState base_of(const ChannelFlowSolution& s) {
  return {s.params, s.grid, s.nu, s.velocity, s.temperature};
}

StabilityResult linear_stability(const BaseState& base, double k, bool all_modes) {
  const ChannelFlowParams& p = base.params;
  const int m = base.grid.n + 1;
  const int size = 4 * m;
  const Operators op{base.grid.d, base.grid.d.cast<Complex>(), k};
  const double e = p.e_n;
  const ContactModel cm = p.contact;
  // The operator column by column: the equations applied to the unit perturbation of each
  // unknown (nu, u_x, u_y, T at each point, in that order).
  Eigen::MatrixXcd lmat(size, size);
  for (int col = 0; col < size; ++col) {
    auto field = [&](int block, const Eigen::VectorXd& v) {
      Field f{v.array(), Eigen::ArrayXcd::Zero(m)};
      if (col / m == block) f.d[col % m] = 1;
      return f;
    };
    const Field nu = field(0, base.nu), u = field(1, base.velocity),
                v = field(2, Eigen::VectorXd::Zero(m)), t = field(3, base.temperature);
    const Field rho = (4 / std::numbers::pi) * nu;
    const Field pr =
        of_state(nu, t, [&](auto a, auto b) { return transport(a, b, e, cm).pressure; });
    const Field mu =
        of_state(nu, t, [&](auto a, auto b) { return transport(a, b, e, cm).viscosity; });
    const Field zeta = of_state(nu, t, [&](auto a, auto b) { return transport(a, b, e, cm).bulk; });
    const Field lambda =
        of_state(nu, t, [&](auto a, auto b) { return transport(a, b, e, cm).conductivity; });
    const Field gamma =
        of_state(nu, t, [&](auto a, auto b) { return transport(a, b, e, cm).dissipation; });
    const Field ux = op.dx(u), uy = op.dy(u), vx = op.dx(v), vy = op.dy(v);
    const Field tx = op.dx(t), ty = op.dy(t);
    const Field div = ux + vy;
    // 2-D Newtonian stress: -p I + zeta (div u) I + mu (grad u + grad u^T - (div u) I).
    const Field sxx = -pr + zeta * div + mu * (ux - vy);
    const Field syy = -pr + zeta * div + mu * (vy - ux);
    const Field sxy = mu * (uy + vx);
    const Field qx = -(lambda * tx), qy = -(lambda * ty);
    Field gravity{p.gravity * rho.v, p.gravity * rho.d};
    const Field mass = -(op.dx(rho * u) + op.dy(rho * v));
    const Field xm = -(rho * (u * ux + v * uy)) + op.dx(sxx) + op.dy(sxy) + gravity;
    const Field ym = -(rho * (u * vx + v * vy)) + op.dx(sxy) + op.dy(syy);
    const Field en = -(rho * (u * tx + v * ty)) - op.dx(qx) - op.dy(qy) + sxx * ux +
                     sxy * (uy + vx) + syy * vy - gamma;
    Eigen::VectorXcd r(size);
    r.segment(0, m) = mass.d.matrix();
    r.segment(m, m) = xm.d.matrix();
    r.segment(2 * m, m) = ym.d.matrix();
    r.segment(3 * m, m) = en.d.matrix();
    // Wall rows: no penetration, the wall's shear and its flux of fluctuation energy.
    for (int wall = 0; wall < 2; ++wall) {
      const int i = wall == 0 ? 0 : m - 1;
      const double sign = wall == 0 ? 1 : -1;  // +y points into the gas at the lower wall
      double value = 0;
      const Complex shear = wall_linear(
          pr, t, u, i,
          [&](auto a, auto b, auto c) { return wall_fluxes(a, b, c, p.e_w, p.beta_w).shear; },
          value);
      const Complex energy = wall_linear(
          pr, t, u, i,
          [&](auto a, auto b, auto c) { return wall_fluxes(a, b, c, p.e_w, p.beta_w).energy_in; },
          value);
      r[m + i] = sign * sxy.d[i] - shear;
      r[2 * m + i] = v.d[i];
      r[3 * m + i] = sign * qy.d[i] - energy;
    }
    lmat.col(col) = r;
  }
  // Time derivatives: (4/pi) d(nu)/dt and rho d(u_x, u_y, T)/dt; none in the wall rows.
  Eigen::VectorXd bdiag(size);
  const Eigen::VectorXd rho0 = (4 / std::numbers::pi) * base.nu;
  bdiag.segment(0, m).setConstant(4 / std::numbers::pi);
  for (int b = 1; b < 4; ++b) bdiag.segment(b * m, m) = rho0;
  std::vector<int> wall_idx, rest;
  for (int i = 0; i < size; ++i) {
    const int point = i % m;
    (i >= m && (point == 0 || point == m - 1) ? wall_idx : rest).push_back(i);
  }
  const int nb = int(wall_idx.size()), nr = int(rest.size());
  auto block = [&](const std::vector<int>& rows, const std::vector<int>& cols) {
    Eigen::MatrixXcd out(rows.size(), cols.size());
    for (std::size_t a = 0; a < rows.size(); ++a)
      for (std::size_t b = 0; b < cols.size(); ++b) out(a, b) = lmat(rows[a], cols[b]);
    return out;
  };
  // The wall rows fix the wall values from the rest: w = -L_ww^-1 L_wr r.
  const Eigen::MatrixXcd lww = block(wall_idx, wall_idx);
  const Eigen::MatrixXcd elim = -lww.fullPivLu().solve(block(wall_idx, rest));
  Eigen::MatrixXcd a = block(rest, rest) + block(rest, wall_idx) * elim;
  for (int i = 0; i < nr; ++i) a.row(i) /= bdiag[rest[i]];
  Eigen::ComplexEigenSolver<Eigen::MatrixXcd> es(a, true);
  if (es.info() != Eigen::Success) throw TheoryError("linear stability: QR did not converge");
  StabilityResult out;
  out.k = k;
  out.eigenvalues = es.eigenvalues();
  // The full eigenvector (wall values restored) of mode j.
  auto full_vector = [&](int j) {
    const Eigen::VectorXcd vr = es.eigenvectors().col(j);
    const Eigen::VectorXcd vw = elim * vr;
    Eigen::VectorXcd full(size);
    for (int i = 0; i < nr; ++i) full[rest[i]] = vr[i];
    for (int i = 0; i < nb; ++i) full[wall_idx[i]] = vw[i];
    return full;
  };
  // Collocating d/dy at the interior points only leaves p' ~ T_N(x), zero derivative there, as a
  // spurious pressure mode (and its mixtures); such modes, and any mode the grid does not
  // resolve, carry a sizeable share of their Chebyshev coefficients in the last two.
  const Eigen::MatrixXd cheb = chebyshev_coefficients(m - 1);
  int best = -1;
  for (int j = 0; j < nr; ++j) {
    const Eigen::VectorXcd f = full_vector(j);
    double tail = 0, total = 0;
    for (int b = 0; b < 4; ++b) {
      const Eigen::VectorXcd c = cheb * f.segment(b * m, m);
      total += c.cwiseAbs().sum();
      tail += std::abs(c[m - 1]) + std::abs(c[m - 2]);
    }
    const bool resolved = tail <= kSpuriousTail * total;
    if (all_modes) out.modes.push_back(mode_of(out.eigenvalues[j], f, m, resolved));
    if (!resolved) {
      ++out.spurious;
      out.unresolved_growth_rate = std::max(out.unresolved_growth_rate, out.eigenvalues[j].real());
      continue;
    }
    if (best < 0 || out.eigenvalues[j].real() > out.eigenvalues[best].real()) best = j;
  }
  if (best < 0) throw TheoryError("linear stability: no resolved mode; use more points");
  out.leading = mode_of(out.eigenvalues[best], full_vector(best), m, true);
  out.growth_rate = out.leading.s.real();
  out.phase_speed = k != 0 ? -out.leading.s.imag() / k : 0;
  return out;
}

}  // namespace gpf::theory
