#include "cli/sweep_command.hpp"

#include <stdexcept>

#include "cli/cli_error.hpp"
#include "cli/run_command.hpp"

namespace gpf {

std::string check_at_least_one(const std::string& text) {
  std::size_t used = 0;
  long long value = 0;
  try {
    value = std::stoll(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == text.size() && value >= 1) return "";
  return "'" + text + "' is not allowed; allowed: a whole number of at least 1";
}

int sweep_command(const SweepOptions& options) {
  const int modes =
      int(options.slurm) + int(options.status) + int(options.list) + int(options.point.has_value());
  if (modes > 1) {
    print_error("sweep: --slurm, --status, --list and --point exclude each other");
    return kExitUsage;
  }
  if (!options.slurm && (!options.sbatch.empty() || options.throttle > 0 || options.dry_run)) {
    print_error("sweep: --sbatch, --throttle and --dry-run go with --slurm");
    return kExitUsage;
  }
  if (options.jobs > 0 && modes > 0) {
    print_error("sweep: -j is for a local sweep, not with --slurm, --status, --list or --point");
    return kExitUsage;
  }
  // --point runs its point with gpf run in this very process.
  const auto run_here = [](const sweep::PointRunRequest& request, std::string& error) {
    RunOptions run;
    run.resume = request.resume;
    run.scene = request.scene;
    run.out = request.out;
    run.overrides = request.overrides;
    run.quiet = request.quiet;
    run.command_line = request.command_line;
    const int status = run_command(run);
    error = last_run_error();
    return status;
  };
  return sweep::run_sweep(options, run_here);
}

}  // namespace gpf
