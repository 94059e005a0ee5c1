#pragma once
// gpf sweep: every point of a scene's [sweep] into its own folder, several at a time, each as a
// child `gpf run` process (docs/scenes.md, "Sweeps"); or the same points as a Slurm job array,
// their state, their list, or one of them (docs/cluster.md).
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "common/exit_status.hpp"

namespace gpf {

struct SweepOptions {
  std::filesystem::path scene;
  std::filesystem::path out;           // empty: renders/<name>/
  std::vector<std::string> overrides;  // --set for every point
  int jobs = 0;                        // points at a time; 0 = the number of cores
  bool quiet = false;
  // --slurm: submit the unfinished points as job arrays (DIR/slurm/array.sh) instead.
  bool slurm = false;
  std::string sbatch;        // --sbatch "ARGS": more sbatch options for every task
  int throttle = 0;          // --throttle K: at most K tasks at once (%K); 0 = no limit
  bool dry_run = false;      // --dry-run: write DIR/slurm/array.sh, submit nothing
  bool status = false;       // --status: done / running / pending / failed per point
  bool list = false;         // --list: the points, one a line
  std::optional<int> point;  // --point I: run point I (0-based, as --list numbers them) here
};

namespace sweep {

// What --point hands to `gpf run` in this process: resume a checkpoint, or start the scene.
struct PointRunRequest {
  std::filesystem::path resume;  // non-empty: resume the run checkpointed here
  std::filesystem::path scene, out;
  std::vector<std::string> overrides;
  bool quiet = false;
  std::string command_line;  // what a person would type for the same run
};
// gpf run itself, given by the command line so that this library stays below it: returns the
// run's exit status and, when that is a failure, sets error to its error line.
using RunInProcess = std::function<int(const PointRunRequest&, std::string& error)>;

// The whole of gpf sweep once its options have been checked against each other: loads the
// sweep, refuses a folder that holds another scene's results, and runs, submits, lists or
// reports. Returns gpf's exit status.
int run_sweep(const SweepOptions& options, const RunInProcess& run_here);

}  // namespace sweep
}  // namespace gpf
