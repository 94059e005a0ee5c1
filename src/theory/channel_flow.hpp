#pragma once
// Steady, fully developed gravity-driven flow of inelastic hard disks between two flat walls,
// from Navier-Stokes-order kinetic theory: a two-point boundary-value problem across the channel
// for the area fraction nu(y), the velocity U(y) along gravity and the temperature T(y), solved
// by Chebyshev collocation and Newton's method (docs/theory.md).
#include <Eigen/Dense>
#include <stdexcept>
#include <string>

#include "theory/chebyshev.hpp"
#include "theory/kinetic.hpp"

namespace gpf::theory {

class TheoryError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ChannelFlowParams {
  double width = 31;            // W in d
  double area_fraction = 0.56;  // mean nu over [0, W]
  double e_n = 0.9;             // disk-disk normal restitution
  double e_w = 0.9;             // disk-wall normal restitution
  double beta_w = 0.9;          // disk-wall tangential restitution (gpf's convention)
  double gravity = 1;           // g along +x
  ContactModel contact = ContactModel::torquato;
  int points = 64;  // N: N + 1 Chebyshev points across the channel
  // Newton stops when the largest step, relative to each unknown's own field, is below
  // step_tolerance and the scaled residual below the larger of residual_tolerance and its
  // round-off floor 100 eps N^4 (docs/theory.md#numerical-method).
  double step_tolerance = 1e-10;
  double residual_tolerance = 1e-9;
  int max_iterations = 60;
};

// What a flat wall does to the gas next to it, from the slip velocity and the gas state there
// (docs/theory.md#wall-conditions). All per unit length of wall and unit time.
template <class S>
struct WallFluxes {
  S collision_rate;  // disk-wall collisions
  S shear;           // x-momentum the wall takes from the gas
  S energy_in;       // fluctuation energy the wall puts into the gas (negative: it takes)
  S dissipation;     // kinetic energy lost in wall collisions
};

template <class S>
WallFluxes<S> wall_fluxes(const S& pressure, const S& t, const S& slip, double e_w, double beta_w) {
  using std::sqrt;
  WallFluxes<S> w;
  // Number density at contact from the wall's normal momentum balance: a Maxwellian half-flux
  // n_c T (1 + e_w) / 2 carries the normal stress p.
  const S contact_density = 2.0 * pressure / ((1 + e_w) * t);
  w.collision_rate = contact_density * sqrt(t / (2 * std::numbers::pi));
  w.shear = (1 - beta_w) * w.collision_rate * slip;
  w.dissipation =
      w.collision_rate * ((1 - beta_w * beta_w) * (t + slip * slip) / 2.0 + (1 - e_w * e_w) * t);
  w.energy_in = w.shear * slip - w.dissipation;
  return w;
}

struct ChannelFlowSolution {
  ChannelFlowParams params;
  ChannelGrid grid;
  // Profiles on the grid's points y_0 = 0 .. y_N = W.
  Eigen::VectorXd nu, velocity, temperature;
  Eigen::VectorXd rho, g0, pressure, shear_stress, viscosity, conductivity, dissipation;
  Eigen::VectorXd heat_flux;  // q_y = -lambda dT/dy
  Eigen::VectorXd knudsen;    // pi / (8 sqrt 2 nu g0_Henderson) / W, as run.h5 defines it
  double normal_stress = 0;   // the uniform p_yy
  // Each wall (0: y = 0, 1: y = W).
  double slip_velocity[2] = {0, 0};
  double wall_shear[2] = {0, 0};
  double wall_dissipation[2] = {0, 0};
  double wall_energy_in[2] = {0, 0};
  // Integrals over [0, W] by the grid's quadrature.
  double mean_area_fraction = 0;
  double weight = 0;            // integral of rho g: the weight per unit length of channel
  double gravity_work = 0;      // integral of rho g U
  double bulk_dissipation = 0;  // integral of the collisional loss
  double mass_flux = 0;         // integral of rho U
  // How the solution was found.
  int iterations = 0;          // Newton steps in the last solve
  int continuation_steps = 0;  // 0: solved directly
  std::string continuation;    // "", "e_n" or "area_fraction"
  double residual = 0;         // largest scaled residual at the end
};

// Throws TheoryError naming the scene key whose value the theory cannot take.
void validate(const ChannelFlowParams& params);

// Throws TheoryError saying which parameter is out of range or that Newton's method found no
// solution even with continuation.
ChannelFlowSolution solve_channel_flow(const ChannelFlowParams& params);

}  // namespace gpf::theory
