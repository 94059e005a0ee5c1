#pragma once
// gpf run: one scene from start to run.h5 and summary.json, or the resumption of a killed run.
#include <filesystem>
#include <string>
#include <vector>

#include "common/exit_status.hpp"

namespace gpf {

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
