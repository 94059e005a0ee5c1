#pragma once
// gpf sweep --status: done, running, pending or failed per point, from the point folders and
// from Slurm for the arrays of DIR/slurm/jobs.json.
#include "sweep/sweep_runner.hpp"

namespace gpf::sweep {

// An array task's exit status (DIR/slurm/point-I.exit) that leaves the point to be resumed:
// done (the point is then finished), stopped with a checkpoint, or killed by a stop signal or
// by Slurm's SIGKILL after a time limit. Anything else is a failure.
bool stopped_exit(int status);

// Prints the table of a surveyed runner (SweepRunner::survey) and writes nothing: no index.json,
// no combined replicas. Returns 0 when every point is done, kExitInProgress while Slurm still
// runs or queues some, kExitFailure otherwise.
int sweep_status(const Sweep& sweep, SweepRunner& runner);

}  // namespace gpf::sweep
