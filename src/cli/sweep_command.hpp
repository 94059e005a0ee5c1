#pragma once
// gpf sweep: every point of a scene's [sweep] into its own folder, several at a time, each as a
// child `gpf run` process (docs/scenes.md, "Sweeps"); or the same points as a Slurm job array,
// their state, their list, or one of them (docs/cluster.md).
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace gpf {

// Exit status of gpf sweep --status while points are still running or queued in Slurm.
inline constexpr int kExitInProgress = 4;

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

int sweep_command(const SweepOptions& options);

}  // namespace gpf
