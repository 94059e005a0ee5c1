#pragma once
// Navier-Stokes-order constitutive relations of a gas of smooth, inelastic hard disks in gpf's
// units (d = m = 1), written once as templates so that the steady solver can differentiate them
// with a complex step. The formulas and their sources are in docs/theory.md#constitutive-relations.
#include <cmath>
#include <complex>
#include <numbers>

#include "common/hard_disks.hpp"

namespace gpf::theory {

// Which pair correlation at contact the theory uses.
enum class ContactModel {
  henderson,  // (1 - 7 nu/16) / (1 - nu)^2, diverging only at nu = 1
  // Henderson's up to the freezing point nu_f = 0.69, beyond it Torquato's form (PRE 51, 3170,
  // 1995), continuous at nu_f and diverging as 1 / (nu_m - nu) at nu_m = close packing
  torquato,
};

inline constexpr double kFreezing = 0.69;

template <class S>
S real_part(const S& v) {
  return v;
}
template <class R>
R real_part(const std::complex<R>& v) {
  return v.real();
}

template <class S>
S contact_g0(const S& nu, ContactModel model) {
  if (model == ContactModel::torquato && real_part(nu) > kFreezing) {
    const double gf = henderson_g0(kFreezing);
    return gf * (kClosePacking - kFreezing) / (kClosePacking - nu);
  }
  return (1.0 - 7.0 * nu / 16.0) / ((1.0 - nu) * (1.0 - nu));
}

// The area fraction beyond which contact_g0 has no finite value.
inline double contact_limit(ContactModel model) {
  return model == ContactModel::torquato ? kClosePacking : 1.0;
}

// Local transport properties at (nu, T); e is the disk-disk normal restitution.
template <class S>
struct Transport {
  S rho;           // mass density 4 nu / pi
  S g0;            // pair correlation at contact
  S pressure;      // p = rho T (1 + (1 + e) nu g0)
  S viscosity;     // shear viscosity mu
  S bulk;          // bulk viscosity (only the linear stability needs it)
  S conductivity;  // lambda: heat flux -lambda dT/dy, T per degree of freedom
  S dissipation;   // collisional loss of fluctuation energy per area and time
};

template <class S>
Transport<S> transport(const S& nu, const S& t, double e, ContactModel model) {
  using std::sqrt;
  const double pi = std::numbers::pi;
  Transport<S> k;
  k.rho = 4.0 * nu / pi;
  k.g0 = contact_g0(nu, model);
  const double h = (1 + e) / 2;  // collisional transfer weighted as in Jenkins & Richman 1985
  const S st = sqrt(t);
  k.pressure = k.rho * t * (1.0 + (1 + e) * nu * k.g0);
  // Dilute values of the Chapman-Enskog first Sonine approximation for disks.
  const S mu0 = st / (2 * sqrt(pi));
  const S lambda0 = 2.0 * st / sqrt(pi);
  k.viscosity = mu0 * (1.0 / k.g0 + 2 * h * nu + h * (1 + 8 / pi) * nu * nu * k.g0);
  k.bulk = mu0 * h * (16 / pi) * nu * nu * k.g0;
  k.conductivity = lambda0 * (1.0 / k.g0 + 3 * h * nu + h * (9.0 / 4 + 4 / pi) * nu * nu * k.g0);
  k.dissipation = (16 / (pi * sqrt(pi))) * (1 - e * e) * nu * nu * k.g0 * t * st;
  return k;
}

}  // namespace gpf::theory
