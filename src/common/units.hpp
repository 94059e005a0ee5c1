#pragma once
// The units of every number gpf writes, in one place (docs/file-format.md#units).
//
// Engine units are d = m = 1 and g as given. In files (the `unit` attributes of run.h5) units
// are written in the grammar of the H5MD units module 1.0: factors separated by a space, each a
// unit symbol with an optional signed integer power ("d tau-1"), or a number ("1":
// dimensionless). The symbols belong to gpf's own unit system, declared in run.h5 as
// /h5md/modules/units system = "gpf":
//   d    the disk diameter (length)
//   m    the disk mass
//   tau  the time unit: sqrt(d / g) with gravity, d sqrt(m / T0) without, T0 the initial
//        temperature
// so that a velocity is "d tau-1" (sqrt(g d), or sqrt(T0 / m) without gravity) and a
// temperature, an energy per degree of freedom, "m d+2 tau-2" (m g d, or T0).
// Frames, plots and docs print the same units in the paper's notation (the *_display names).
#include <string>

namespace gpf {

inline constexpr const char* kUnitSystem = "gpf";

// Unit strings in the H5MD grammar; the same with or without gravity (tau changes meaning).
namespace unit {
inline constexpr const char* dimensionless = "1";
inline constexpr const char* length = "d";
inline constexpr const char* inverse_length = "d-1";
inline constexpr const char* time = "tau";
inline constexpr const char* rate = "tau-1";  // per unit time
inline constexpr const char* velocity = "d tau-1";
inline constexpr const char* inverse_velocity = "d-1 tau";  // a density over velocities
inline constexpr const char* temperature = "m d+2 tau-2";   // energy per degree of freedom
inline constexpr const char* energy = "m d+2 tau-2";
inline constexpr const char* power = "m d+2 tau-3";  // energy per unit time
inline constexpr const char* stress = "m tau-2";     // 2-D: force per unit length
inline constexpr const char* force = "m d tau-2";    // momentum per unit time
// Wall-clock time (summary.json's wall_seconds), not simulated time: the SI second.
inline constexpr const char* wall_time = "s";
inline constexpr const char* per_wall_second = "s-1";
}  // namespace unit

// What the unit system's symbols stand for, as /h5md/modules/units states it.
struct UnitSymbols {
  std::string d = "disk diameter";
  std::string m = "disk mass";
  std::string tau;  // "sqrt(d / g)" or "d sqrt(m / T0), T0 the initial temperature"
};

inline UnitSymbols unit_symbols(bool gravity) {
  UnitSymbols s;
  s.tau = gravity ? "sqrt(d / g), g the gravity along x"
                  : "d sqrt(m / T0), T0 the initial temperature per degree of freedom";
  return s;
}

struct UnitNames {
  std::string length = unit::length;
  std::string velocity = unit::velocity, temperature = unit::temperature, stress = unit::stress,
              energy = unit::energy, time = unit::time, rate = unit::rate,
              inverse_velocity = unit::inverse_velocity, power = unit::power;
  // The same in the paper's notation, as frames and plots print them (Unicode, for FreeType).
  std::string velocity_display, temperature_display, time_display;
};

inline UnitNames unit_names(bool gravity) {
  UnitNames u;
  if (gravity) {
    u.velocity_display = "\u221a(g d)", u.temperature_display = "g d";
    u.time_display = "\u221a(d/g)";
  } else {
    u.velocity_display = "\u221a(T\u2080/m)", u.temperature_display = "T\u2080";
    u.time_display = "d/\u221aT\u2080";
  }
  return u;
}

}  // namespace gpf
