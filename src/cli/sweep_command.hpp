#pragma once
// gpf sweep on the command line: the options checked against each other, then the sweep
// library (src/sweep/sweep.hpp) does the work.
#include <string>

#include "sweep/sweep.hpp"

namespace gpf {

// The check of -j and --throttle: "" for a whole number of at least 1, else the error that says
// so (CLI11's PositiveNumber would name the range of a double, 300 digits long).
std::string check_at_least_one(const std::string& text);

int sweep_command(const SweepOptions& options);

}  // namespace gpf
