#pragma once
// gpf sweep on the command line: the options checked against each other, then the sweep
// library (src/sweep/sweep.hpp) does the work.
#include "sweep/sweep.hpp"

namespace gpf {

int sweep_command(const SweepOptions& options);

}  // namespace gpf
