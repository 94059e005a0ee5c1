#include "sweep/sweep.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <fstream>

#include "io/atomic_file.hpp"
#include "run/stop_signal.hpp"
#include "scene/scene.hpp"
#include "sweep/child_process.hpp"
#include "sweep/sweep_runner.hpp"
#include "sweep/sweep_slurm.hpp"
#include "sweep/sweep_status.hpp"
namespace gpf::sweep {

namespace {

int list_points(const Sweep& sweep) {
  int index = 0;
  for (const SweepPoint& p : sweep.points)
    fmt::print("{}\t{}\n", index++, p.folder.empty() ? "." : p.folder);
  return kExitOk;
}

// The replica that finishes its group last combines it: array tasks end separately, and the
// later of two that end together sees both finished (each writes its results before it looks).
int combine_group_of(const SweepOptions& options, const Sweep& sweep, SweepRunner& runner,
                     int index) {
  for (ReplicaGroup& g : runner.groups()) {
    if (std::find(g.points.begin(), g.points.end(), index) == g.points.end()) continue;
    std::vector<ReplicaGroup> one = {g};
    const auto done = [&](int i) { return finished_run_folder(runner.runs()[std::size_t(i)].dir); };
    return combine_finished_groups(one, sweep, done, options.quiet) ? kExitFailure : kExitOk;
  }
  return kExitOk;
}

// Runs point I in this process, as a local sweep's child would: skipped when finished, resumed
// from its checkpoint, or started. Its failure is noted in the point's failed.txt.
int run_point(const SweepOptions& options, const Sweep& sweep, SweepRunner& runner, int index,
              const RunInProcess& run_here) {
  PointRun& r = runner.runs()[std::size_t(index)];
  std::vector<std::string> conflicts;
  runner.survey(r, conflicts);
  if (r.conflict) {
    print_error(r.error);
    print_error(
        fmt::format("refusing to run point {} of the sweep {}: use another --out, or "
                    "delete the folder named above",
                    index, sweep.name));
    return kExitUsage;
  }
  if (r.status == Status::failed) {
    print_error(fmt::format("{}: {}", r.name, r.error));
    return kExitFailure;
  }
  if (r.status == Status::finished) {
    if (!options.quiet) fmt::print("gpf: point {} {}: already finished, skipped\n", index, r.name);
    return combine_group_of(options, sweep, runner, index);
  }
  install_stop_handlers();
  std::error_code ec;
  fs::create_directories(r.dir, ec);
  fs::remove(r.dir / kFailedName, ec);
  const std::vector<std::string> args = runner.run_arguments(r);
  if (!options.quiet) {
    fmt::print("gpf: point {} {}: {} ({})\n", index, r.name,
               r.action == Action::resumed ? "resumed" : "started", command_text(args));
    std::fflush(stdout);
  }
  PointRunRequest run;
  if (r.action == Action::resumed) {
    run.resume = r.dir;
  } else {
    run.scene = sweep.path;
    run.out = r.dir;
    run.overrides = r.point->scene.overrides;
  }
  run.quiet = options.quiet;
  run.command_line = command_text(args);
  std::string why;
  const int status = run_here(run, why);
  if (status != kExitOk && status != kExitStopped) {
    try {
      write_file_atomically(r.dir / kFailedName, fmt::format("exit status {}{}{}\n", status,
                                                             why.empty() ? "" : ": ", why));
    } catch (const std::exception&) {
    }
  }
  return status == kExitOk ? combine_group_of(options, sweep, runner, index) : status;
}

// DIR/index.json names the sweep written there, its keys and the --set it was run with. Looking
// at the folder (--status) or submitting it (--slurm) as another sweep would report or queue
// points that are not the ones there: the first difference, "" if none or there is no index.
std::string index_difference(const fs::path& out, const Sweep& sweep,
                             const std::vector<std::string>& overrides) {
  const fs::path path = out / "index.json";
  std::ifstream in(path);
  if (!in) return "";
  Json index;
  try {
    index = Json::parse(in);
  } catch (const Json::exception&) {
    return "";  // not evidence of another sweep; a local sweep writes it again
  }
  const auto set_text = [](const Json& list) {
    std::string text;
    for (const Json& o : list)
      text += " --set " + shell_quote(o.is_string() ? o.get<std::string>() : o.dump());
    return text.empty() ? std::string(" no --set") : text;
  };
  const Json name = index.value("name", Json()), keys = index.value("keys", Json::array()),
             written = index.value("overrides", Json::array());
  if (name != sweep.name)
    return fmt::format("{} is the index of the sweep {}, not of {}", path.string(), name.dump(),
                       Json(sweep.name).dump());
  if (keys != Json(sweep.keys))
    return fmt::format("{} sweeps {}, the scene {} sweeps {}", path.string(), keys.dump(),
                       sweep.path.string(), Json(sweep.keys).dump());
  if (written != Json(overrides))
    return fmt::format("{} was written with{}, this command has{}", path.string(),
                       set_text(written), set_text(Json(overrides)));
  return "";
}

}  // namespace

int run_sweep(const SweepOptions& options, const RunInProcess& run_here) {
  Sweep sweep;
  try {
    sweep = load_sweep(options.scene, options.overrides);
  } catch (const SceneError& e) {
    print_error(e.what());
    return kExitUsage;
  }
  if (options.list) return list_points(sweep);
  if (options.point && (*options.point < 0 || *options.point >= int(sweep.points.size()))) {
    print_error(fmt::format("--point {}: the sweep {} has points 0 to {} (gpf sweep --list)",
                            *options.point, sweep.name, sweep.points.size() - 1));
    return kExitUsage;
  }
  fs::path out = options.out.empty() ? fs::path("renders") / sweep.name : options.out;
  if (options.slurm) {
    // The tasks run elsewhere, from another directory: every path in the script is absolute.
    std::error_code ec;
    out = fs::absolute(out, ec).lexically_normal();
    sweep.path = fs::absolute(sweep.path, ec).lexically_normal();
  }
  SweepRunner runner(options, sweep, out);
  const char* doing = options.status ? "report on" : options.slurm ? "submit" : "run";
  if (options.status || options.slurm) {
    if (const std::string d = index_difference(out, sweep, options.overrides); !d.empty()) {
      print_error(d);
      print_error(
          fmt::format("refusing to {} the sweep {} in {}: give the scene and --set it was "
                      "run with, or use another --out",
                      doing, sweep.name, out.string()));
      return kExitUsage;
    }
  }
  try {
    if (options.point) return run_point(options, sweep, runner, *options.point, run_here);
  } catch (const std::exception& e) {
    print_error(e.what());
    return kExitFailure;
  }
  const std::vector<std::string> conflicts = runner.survey();
  if (!conflicts.empty()) {
    // Reusing another scene's results under this sweep's name would make index.json lie, and
    // overwriting them could destroy hours of work: neither happens without the user.
    for (const auto& c : conflicts) print_error(c);
    print_error(
        fmt::format("refusing to {} the sweep {} {} {}: use another --out, or delete "
                    "the folders named above",
                    doing, sweep.name, options.status ? "in" : "into", out.string()));
    return kExitUsage;
  }
  try {
    if (options.status) return sweep_status(sweep, runner);
  } catch (const std::exception& e) {
    print_error(e.what());
    return kExitFailure;
  }
  try {
    fs::create_directories(out);
  } catch (const fs::filesystem_error& e) {
    print_error(
        fmt::format("cannot create the output directory {}: {}", out.string(), e.code().message()));
    return kExitFailure;
  }
  try {
    if (options.slurm) return submit_slurm(options, sweep, runner);
    return runner.run();
  } catch (const std::exception& e) {
    print_error(e.what());
    return kExitFailure;
  }
}

}  // namespace gpf::sweep
