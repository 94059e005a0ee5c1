#pragma once
// The currency between statistics and file writers: a named array with its unit. Statistics
// produce them, the HDF5 writer stores them, plots read them back; neither side knows the other.
#include <cstddef>
#include <string>
#include <vector>

namespace gpf {

struct Observable {
  std::string path;                // relative to /observables, e.g. "profiles/Ux"
  std::vector<std::size_t> shape;  // row-major; empty = scalar
  std::vector<double> values;      // product(shape) values (1 for a scalar)
  std::string unit;                // engine units, e.g. "sqrt(g d)", "1" if dimensionless
  std::string description;         // one line: what it is, how it was computed
};

// Physical scales of a run, stored as attributes so that users can convert to the paper's
// units (velocity in sqrt(g W), temperature in g W).
struct RunScales {
  double width = 0;        // W in d
  double velocity = 0;     // sqrt(g W) (or sqrt(T0) with gravity off)
  double temperature = 0;  // g W (or T0)
  bool gravity = true;
};

}  // namespace gpf
