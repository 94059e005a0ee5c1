#pragma once
// gpf sweep --slurm: the job array script, its submission with sbatch, and what squeue and
// sacct say of the tasks (docs/cluster.md).
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "sweep/sweep_runner.hpp"

namespace gpf::sweep {

// Slurm's own default, for --dry-run where no scontrol answers.
inline constexpr int kDefaultMaxArraySize = 1001;

// Where gpf sweep --slurm keeps its files: DIR/slurm/.
std::filesystem::path slurm_dir(const std::filesystem::path& out);

// One job array this sweep submitted (DIR/slurm/jobs.json).
struct ArrayRecord {
  std::string job;  // the array's job id
  int offset = 0;   // task T runs point offset + T
  std::vector<int> points;
};
std::vector<ArrayRecord> read_arrays(const std::filesystem::path& out);

// What Slurm says of a point's task: "12_3", RUNNING, why it waits, where it runs.
struct TaskState {
  std::string id, state, reason, node, elapsed;
  int array = -1;  // position in jobs.json: the newest record of a point wins
};
bool running_state(const std::string& s);
bool queued_state(const std::string& s);
bool failed_state(const std::string& s);
// The state of every point's newest task by point index; `queried` is false when Slurm did not
// answer (or is not there).
std::map<int, TaskState> task_states(const std::vector<ArrayRecord>& arrays, bool& queried);

// Slurm's list syntax for sorted task ids: "0-3,5,7-8".
std::string id_list(const std::vector<int>& ids);

// Submits the points that are neither finished nor queued (or, with --dry-run, only writes the
// script and prints the sbatch commands); the exit status.
int submit_slurm(const SweepOptions& options, const Sweep& sweep, SweepRunner& runner);

}  // namespace gpf::sweep
