#pragma once
// The units of every number gpf writes, in one place. Engine units are d = m = 1 and g as given;
// with gravity off, velocities are measured in sqrt(T0/m), T0 the initial temperature
// (docs/model.md#units).
#include <string>

namespace gpf {

struct UnitNames {
  std::string length = "d";
  std::string velocity, temperature, stress, energy, time, rate;
  // As frames and plots print them (Unicode, for FreeType).
  std::string velocity_display, temperature_display, time_display;
};

inline UnitNames unit_names(bool gravity) {
  UnitNames u;
  if (gravity) {
    u.velocity = "sqrt(g d)", u.temperature = "g d", u.stress = "m g / d", u.energy = "m g d";
    u.time = "sqrt(d / g)", u.rate = "sqrt(g / d)";
    u.velocity_display = "\u221a(g d)", u.temperature_display = "g d";
    u.time_display = "\u221a(d/g)";
  } else {
    u.velocity = "sqrt(T0 / m)", u.temperature = "T0", u.stress = "T0 / d^2", u.energy = "T0";
    u.time = "d sqrt(m / T0)", u.rate = "sqrt(T0 / m) / d";
    u.velocity_display = "\u221a(T\u2080/m)", u.temperature_display = "T\u2080";
    u.time_display = "d/\u221aT\u2080";
  }
  return u;
}

}  // namespace gpf
