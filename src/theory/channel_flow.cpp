#include "theory/channel_flow.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <optional>

namespace gpf::theory {
namespace {

using Complex = std::complex<double>;
template <class S>
using Vec = Eigen::Matrix<S, Eigen::Dynamic, 1>;

// Sizes the residual's equations are measured in, so that one tolerance fits all of them.
struct Scales {
  double momentum = 1, momentum_wall = 1, energy = 1, energy_wall = 1, pressure = 1;
};

struct Problem {
  ChannelFlowParams p;
  ChannelGrid grid;
  Eigen::MatrixXcd dc;  // the derivative for complex arguments
  int m = 0;            // points per field, N + 1
  Problem(const ChannelFlowParams& params)
      : p(params), grid(channel_grid(params.points, params.width)) {
    dc = grid.d.cast<Complex>();
    m = grid.n + 1;
  }
  template <class S>
  Vec<S> derivative(const Vec<S>& f) const {
    if constexpr (std::is_same_v<S, double>)
      return grid.d * f;
    else
      return dc * f;
  }
};

// Unknowns: nu_0..nu_N, U_0..U_N, T_0..T_N, then the normal stress P. Equations, in the same
// number: x-momentum and energy at the interior points with the wall conditions at both ends,
// p(nu, T) = P at every point, and the mean area fraction.
template <class S>
Vec<S> residual(const Problem& pr, const Vec<S>& x, const Scales& sc) {
  const int m = pr.m;
  const ChannelFlowParams& p = pr.p;
  const Vec<S> nu = x.segment(0, m), u = x.segment(m, m), t = x.segment(2 * m, m);
  const S big_p = x[3 * m];
  Vec<S> rho(m), press(m), mu(m), lambda(m), gamma(m);
  for (int i = 0; i < m; ++i) {
    const Transport<S> k = transport(nu[i], t[i], p.e_n, p.contact);
    rho[i] = k.rho, press[i] = k.pressure, mu[i] = k.viscosity, lambda[i] = k.conductivity;
    gamma[i] = k.dissipation;
  }
  const Vec<S> du = pr.derivative(u), dt = pr.derivative(t);
  const Vec<S> shear = mu.cwiseProduct(du), flux = lambda.cwiseProduct(dt);
  const Vec<S> dshear = pr.derivative(shear), dflux = pr.derivative(flux);
  Vec<S> r(3 * m + 1);
  for (int i = 1; i < m - 1; ++i) {
    r[i] = (dshear[i] + rho[i] * p.gravity) / sc.momentum;
    r[m + i] = (dflux[i] + mu[i] * du[i] * du[i] - gamma[i]) / sc.energy;
  }
  // Lower wall (y = 0): the gas's shear stress is what the wall takes, and the heat flux
  // q_y = -lambda dT/dy, pointing into the gas there, is what the wall puts in. The upper wall
  // mirrors both.
  const WallFluxes<S> lo = wall_fluxes(press[0], t[0], u[0], p.e_w, p.beta_w);
  const WallFluxes<S> hi = wall_fluxes(press[m - 1], t[m - 1], u[m - 1], p.e_w, p.beta_w);
  r[0] = (shear[0] - lo.shear) / sc.momentum_wall;
  r[m - 1] = (-shear[m - 1] - hi.shear) / sc.momentum_wall;
  r[m] = (-flux[0] - lo.energy_in) / sc.energy_wall;
  r[2 * m - 1] = (flux[m - 1] - hi.energy_in) / sc.energy_wall;
  for (int i = 0; i < m; ++i) r[2 * m + i] = (press[i] - big_p) / sc.pressure;
  S mean = 0;
  for (int i = 0; i < m; ++i) mean += pr.grid.weights[i] * nu[i];
  r[3 * m] = mean / p.width - p.area_fraction;
  return r;
}

// Exact to round-off: the complex step f(x + i h) = f(x) + i h f'(x) + O(h^2) has no
// cancellation, so h can be tiny.
Eigen::MatrixXd jacobian(const Problem& pr, const Eigen::VectorXd& x, const Scales& sc) {
  const int n = int(x.size());
  Eigen::MatrixXd j(n, n);
  Vec<Complex> xc = x.cast<Complex>();
  for (int k = 0; k < n; ++k) {
    const double h = 1e-30 * std::max(1.0, std::abs(x[k]));
    xc[k] += Complex(0, h);
    j.col(k) = residual(pr, xc, sc).imag() / h;
    xc[k] = x[k];
  }
  return j;
}

Scales scales_of(const Problem& pr, const Eigen::VectorXd& x) {
  const ChannelFlowParams& p = pr.p;
  const int m = pr.m;
  Scales s;
  const double rho_mean = 4 * p.area_fraction / std::numbers::pi;
  s.momentum = rho_mean * p.gravity;
  s.momentum_wall = rho_mean * p.gravity * p.width / 2;
  const double umax = std::max(1e-12, x.segment(m, m).cwiseAbs().maxCoeff());
  s.energy = rho_mean * p.gravity * umax;
  s.energy_wall = s.energy * p.width / 2;
  s.pressure = std::max(1e-300, std::abs(x[3 * m]));
  return s;
}

// The admissible region: T > 0, 0 < nu below the divergence of g0.
bool admissible(const Problem& pr, const Eigen::VectorXd& x) {
  const int m = pr.m;
  const double limit = contact_limit(pr.p.contact);
  for (int i = 0; i < m; ++i) {
    const double nu = x[i], t = x[2 * m + i];
    if (!(nu > 0 && nu < limit * (1 - 1e-9) && t > 0 && std::isfinite(x[m + i]))) return false;
  }
  return std::isfinite(x[3 * m]) && x[3 * m] > 0;
}

struct NewtonResult {
  bool converged = false;
  int iterations = 0;
  double residual = 0;
  std::string why;
};

// The scaled residual cannot go below the round-off of two Chebyshev derivatives in a row, which
// grows as N^4 (about 4e-7 at N = 64 with the factor 100).
double residual_floor(const ChannelFlowParams& p) {
  return std::max(p.residual_tolerance,
                  100 * std::numeric_limits<double>::epsilon() * std::pow(double(p.points), 4));
}

NewtonResult newton(const Problem& pr, Eigen::VectorXd& x) {
  NewtonResult out;
  const ChannelFlowParams& p = pr.p;
  const int m = pr.m;
  const double floor = residual_floor(p);
  for (int it = 0; it < p.max_iterations; ++it) {
    const Scales sc = scales_of(pr, x);
    const Eigen::VectorXd r = residual<double>(pr, x, sc);
    const double r0 = r.cwiseAbs().maxCoeff();
    const Eigen::MatrixXd j = jacobian(pr, x, sc);
    Eigen::PartialPivLU<Eigen::MatrixXd> lu(j);
    const Eigen::VectorXd dx = -lu.solve(r);
    if (!dx.allFinite()) {
      out.why = "singular Jacobian";
      return out;
    }
    // Damped step: halve until the state stays admissible and the residual drops.
    double a = 1;
    Eigen::VectorXd next;
    double r1 = 0;
    bool accepted = false;
    for (int h = 0; h < 40; ++h, a /= 2) {
      next = x + a * dx;
      if (!admissible(pr, next)) continue;
      r1 = residual<double>(pr, next, sc).cwiseAbs().maxCoeff();
      if (std::isfinite(r1) && (r1 < (1 - 1e-4 * a) * r0 || r0 < floor)) {
        accepted = true;
        break;
      }
    }
    out.iterations = it + 1;
    if (!accepted) {
      out.why = fmt::format("no step reduced the residual (at {:.3g})", r0);
      out.residual = r0;
      return out;
    }
    // Each unknown against its own field's size: nu, U, T and P.
    double step = 0;
    for (int f = 0; f < 3; ++f) {
      const double size = std::max(1e-300, x.segment(f * m, m).cwiseAbs().maxCoeff());
      step = std::max(step, (a * dx.segment(f * m, m)).cwiseAbs().maxCoeff() / size);
    }
    step = std::max(step, std::abs(a * dx[3 * m]) / std::abs(x[3 * m]));
    x = next;
    out.residual = residual<double>(pr, x, scales_of(pr, x)).cwiseAbs().maxCoeff();
    if (step < p.step_tolerance && out.residual < floor) {
      out.converged = true;
      return out;
    }
  }
  out.why = fmt::format("not converged in {} Newton steps (residual {:.3g})", p.max_iterations,
                        out.residual);
  return out;
}

// A uniform state with the parabolic velocity of a constant viscosity, its temperature chosen so
// that gravity's work equals the losses at disks and walls.
Eigen::VectorXd initial_guess(const Problem& pr) {
  const ChannelFlowParams& p = pr.p;
  const int m = pr.m;
  const double nu = p.area_fraction, w = p.width, g = p.gravity;
  const double rho = 4 * nu / std::numbers::pi;
  struct Guess {
    double slip, centre_rise, balance;
  };
  auto at = [&](double t) {
    const Transport<double> k = transport(nu, t, p.e_n, p.contact);
    const WallFluxes<double> unit = wall_fluxes(k.pressure, t, 1.0, p.e_w, p.beta_w);
    const double slip = rho * g * w / 2 / unit.shear;  // unit.shear: wall stress per unit slip
    const double rise = rho * g * w * w / (8 * k.viscosity);
    // The mean of slip + rise * 4 s (1 - s) over s = y / W is slip + 2 rise / 3.
    const double work = rho * g * w * (slip + 2 * rise / 3);
    const WallFluxes<double> wall = wall_fluxes(k.pressure, t, slip, p.e_w, p.beta_w);
    const double loss = k.dissipation * w + 2 * wall.dissipation;
    return Guess{slip, rise, work - loss};
  };
  double lo = std::log(1e-10), hi = std::log(1e10);
  for (int i = 0; i < 200; ++i) {
    const double mid = (lo + hi) / 2;
    (at(std::exp(mid)).balance > 0 ? lo : hi) = mid;
  }
  const double t = std::exp((lo + hi) / 2);
  const Guess guess = at(t);
  Eigen::VectorXd x(3 * m + 1);
  for (int i = 0; i < m; ++i) {
    const double s = pr.grid.y[i] / w;
    x[i] = nu;
    x[m + i] = guess.slip + guess.centre_rise * 4 * s * (1 - s);
    x[2 * m + i] = t;
  }
  x[3 * m] = transport(nu, t, p.e_n, p.contact).pressure;
  return x;
}

ChannelFlowSolution unpack(const Problem& pr, const Eigen::VectorXd& x) {
  ChannelFlowSolution s;
  const ChannelFlowParams& p = pr.p;
  const int m = pr.m;
  s.params = p;
  s.grid = pr.grid;
  s.nu = x.segment(0, m), s.velocity = x.segment(m, m), s.temperature = x.segment(2 * m, m);
  s.normal_stress = x[3 * m];
  for (Eigen::VectorXd* v :
       {&s.rho, &s.g0, &s.pressure, &s.viscosity, &s.conductivity, &s.dissipation, &s.knudsen})
    v->resize(m);
  for (int i = 0; i < m; ++i) {
    const Transport<double> k = transport(s.nu[i], s.temperature[i], p.e_n, p.contact);
    s.rho[i] = k.rho, s.g0[i] = k.g0, s.pressure[i] = k.pressure, s.viscosity[i] = k.viscosity;
    s.conductivity[i] = k.conductivity, s.dissipation[i] = k.dissipation;
    s.knudsen[i] =
        std::numbers::pi / (8 * std::sqrt(2.0) * s.nu[i] * henderson_g0(s.nu[i])) / p.width;
  }
  const Eigen::VectorXd du = pr.grid.d * s.velocity, dt = pr.grid.d * s.temperature;
  s.shear_stress = s.viscosity.cwiseProduct(du);
  s.heat_flux = -s.conductivity.cwiseProduct(dt);
  for (int wall = 0; wall < 2; ++wall) {
    const int i = wall == 0 ? 0 : m - 1;
    const WallFluxes<double> f =
        wall_fluxes(s.pressure[i], s.temperature[i], s.velocity[i], p.e_w, p.beta_w);
    s.slip_velocity[wall] = s.velocity[i];
    s.wall_shear[wall] = f.shear;
    s.wall_dissipation[wall] = f.dissipation;
    s.wall_energy_in[wall] = f.energy_in;
  }
  const Eigen::VectorXd& w = pr.grid.weights;
  s.mean_area_fraction = w.dot(s.nu) / p.width;
  s.weight = p.gravity * w.dot(s.rho);
  s.gravity_work = p.gravity * w.dot(s.rho.cwiseProduct(s.velocity));
  s.bulk_dissipation = w.dot(s.dissipation);
  s.mass_flux = w.dot(s.rho.cwiseProduct(s.velocity));
  return s;
}

// Follows the solution from an easy parameter value to the wanted one, with steps that grow
// after a success and halve after a failure.
std::optional<Eigen::VectorXd> continuation(const ChannelFlowParams& target,
                                            double ChannelFlowParams::*key, double start,
                                            int& steps, int& last_iterations) {
  ChannelFlowParams p = target;
  p.*key = start;
  Eigen::VectorXd x = initial_guess(Problem(p));
  if (!newton(Problem(p), x).converged) return std::nullopt;
  double at = start, dv = (target.*key - start) / 4;
  while (steps < 400) {
    if (std::abs(dv) < 1e-7 * std::max(1.0, std::abs(target.*key - start))) return std::nullopt;
    const double next = std::abs(target.*key - at) <= std::abs(dv) ? target.*key : at + dv;
    p.*key = next;
    Eigen::VectorXd trial = x;
    const Problem pr(p);
    const NewtonResult r = newton(pr, trial);
    ++steps;
    if (r.converged) {
      x = trial, at = next, last_iterations = r.iterations;
      if (next == target.*key) return x;
      dv *= 1.5;
    } else {
      dv /= 2;
    }
  }
  return std::nullopt;
}

}  // namespace

void validate(const ChannelFlowParams& p) {
  auto bad = [](const std::string& what) { throw TheoryError(what); };
  if (!(p.width > 1)) bad(fmt::format("system.width = {} must exceed 1 d", p.width));
  if (!(p.area_fraction > 0 && p.area_fraction < contact_limit(p.contact)))
    bad(fmt::format("system.area_fraction = {} must lie in (0, {})", p.area_fraction,
                    contact_limit(p.contact)));
  if (!(p.gravity > 0))
    bad(fmt::format("system.gravity = {}: the theory describes flow driven by gravity (> 0)",
                    p.gravity));
  if (!(p.e_n > 0 && p.e_n <= 1)) bad(fmt::format("collisions.e_n = {} must lie in (0, 1]", p.e_n));
  if (!(p.e_w > 0 && p.e_w <= 1)) bad(fmt::format("collisions.e_w = {} must lie in (0, 1]", p.e_w));
  if (!(p.beta_w >= 0 && p.beta_w < 1))
    bad(
        fmt::format("collisions.beta_w = {}: walls with beta_w = 1 take no momentum, so no "
                    "steady flow exists; the theory needs 0 <= beta_w < 1",
                    p.beta_w));
  if (p.points < 8 || p.points > 400)
    bad(fmt::format("{} Chebyshev points: between 8 and 400 are allowed", p.points));
}

ChannelFlowSolution solve_channel_flow(const ChannelFlowParams& params) {
  validate(params);
  const Problem pr(params);
  Eigen::VectorXd x = initial_guess(pr);
  const NewtonResult direct = newton(pr, x);
  if (direct.converged) {
    ChannelFlowSolution s = unpack(pr, x);
    s.iterations = direct.iterations;
    s.residual = direct.residual;
    return s;
  }
  struct Route {
    double ChannelFlowParams::*key;
    double start;
    const char* name;
  };
  std::vector<Route> routes;
  if (params.e_n < 0.99) routes.push_back({&ChannelFlowParams::e_n, 0.99, "e_n"});
  if (params.area_fraction > 0.05)
    routes.push_back({&ChannelFlowParams::area_fraction, 0.05, "area_fraction"});
  for (const Route& route : routes) {
    int steps = 0, iterations = 0;
    if (auto found = continuation(params, route.key, route.start, steps, iterations)) {
      ChannelFlowSolution s = unpack(pr, *found);
      s.iterations = iterations;
      s.continuation_steps = steps;
      s.continuation = route.name;
      s.residual = residual<double>(pr, *found, scales_of(pr, *found)).cwiseAbs().maxCoeff();
      return s;
    }
  }
  throw TheoryError(fmt::format(
      "no steady solution found for W = {}, nu = {}, e_n = {}, e_w = {}, beta_w = {} on N = {} "
      "Chebyshev intervals: Newton's method from a uniform state: {}; continuation in e_n from "
      "0.99 and in "
      "the area fraction from 0.05 failed too",
      params.width, params.area_fraction, params.e_n, params.e_w, params.beta_w, params.points,
      direct.why));
}

}  // namespace gpf::theory
