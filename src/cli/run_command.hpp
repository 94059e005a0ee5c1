#pragma once
// gpf run: one scene from start to run.h5 and summary.json, or the resumption of a killed run.
#include <filesystem>
#include <string>
#include <vector>

namespace gpf {

// Exit statuses of gpf: 2 for a bad command line or scene (nothing was run or written), 1 for a
// failure while running or writing, 3 for a run stopped by SIGTERM, SIGINT or SIGUSR1 after it
// wrote its checkpoint (gpf run --resume continues it; docs/cluster.md).
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;
inline constexpr int kExitStopped = 3;

struct RunOptions {
  std::filesystem::path scene;
  std::filesystem::path out;           // empty: renders/<name>/
  std::vector<std::string> overrides;  // --set section.key=value, in order
  bool quiet = false;
  std::filesystem::path resume;  // non-empty: continue the run checkpointed in this dir
  std::string command_line;      // as typed, stored in run.h5
  std::string gl;                // --gl: replaces render.gl (also when resuming)
  bool force = false;            // --force: replace the run in the output directory
};

int run_command(const RunOptions& options);
// The last error run_command printed (its message, without kErrorPrefix), for gpf sweep --point's
// note of a failed point; empty if none.
const std::string& last_run_error();

}  // namespace gpf
