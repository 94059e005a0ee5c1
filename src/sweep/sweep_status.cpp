#include "sweep/sweep_status.hpp"

#include <signal.h>

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>

#include "run/progress.hpp"
#include "sweep/child_process.hpp"
#include "sweep/sweep_slurm.hpp"

namespace gpf::sweep {

bool stopped_exit(int status) {
  if (status == kExitOk || status == kExitStopped) return true;
  const int signal = status - 128;
  return signal == SIGTERM || signal == SIGINT || signal == SIGUSR1 || signal == SIGKILL;
}

namespace {

std::string read_first_line(const fs::path& p) {
  std::ifstream in(p);
  std::string line;
  std::getline(in, line);
  return line;
}

std::string age_text(const fs::path& p) {
  std::error_code ec;
  const auto t = fs::last_write_time(p, ec);
  if (ec) return "?";
  const double s = std::chrono::duration<double>(fs::file_time_type::clock::now() - t).count();
  return format_duration(std::max(0.0, s));
}

// One line of the table: the point's state ("done", "running", "pending" or "failed") and
// what tells so. The point's status and error follow what Slurm and the files say.
struct Row {
  std::string index, state, folder, detail;
};

Row point_row(PointRun& r, const TaskState* task, const fs::path& dir) {
  std::string state, detail;
  if (task) r.slurm_id = task->id, r.slurm_state = task->state;
  const std::string checkpoint = r.has_checkpoint ? fmt::format("checkpoint written {} ago",
                                                                age_text(r.dir / "checkpoint.gpf"))
                                                  : std::string();
  const fs::path exit_file = dir / fmt::format("point-{}.exit", r.index);
  const std::string log = fs::exists(dir / fmt::format("point-{}.log", r.index))
                              ? (dir / fmt::format("point-{}.log", r.index)).string()
                              : (r.dir / kLogName).string();
  const std::string exit_status = fs::exists(exit_file) ? read_first_line(exit_file) : "";
  if (r.status == Status::finished) {
    state = "done";
    const auto number = [&](const char* key) {
      return r.values.contains(key) && r.values[key].is_number() ? r.values[key].get<double>()
                                                                 : NAN;
    };
    detail = fmt::format("{}, momentum balance {:.4f} +- {:.4f}", duration_text(r.wall_seconds),
                         number("momentum_balance"), number("momentum_balance_err"));
  } else if (r.status == Status::failed) {
    state = "failed";
    detail = r.error;
  } else if (task && running_state(task->state)) {
    state = "running";
    r.status = Status::running;
    detail =
        fmt::format("slurm {} {} on {} for {}", task->id, task->state, task->node, task->elapsed);
    if (!checkpoint.empty()) detail += "; " + checkpoint;
  } else if (task && queued_state(task->state)) {
    state = "pending";
    detail = fmt::format("slurm {} {} ({})", task->id, task->state, task->reason);
    if (!checkpoint.empty()) detail += "; " + checkpoint;
  } else if (fs::exists(r.dir / kFailedName)) {
    state = "failed";
    r.status = Status::failed;
    r.error = read_first_line(r.dir / kFailedName);
    detail = r.error + "; log: " + log;
  } else if (!exit_status.empty() && !stopped_exit(std::atoi(exit_status.c_str()))) {
    state = "failed";
    r.status = Status::failed;
    r.error = fmt::format("exit status {}{}", exit_status,
                          task ? fmt::format(" (slurm {} {})", task->id, task->state) : "");
    const std::string why = last_line(log);
    if (!why.empty()) r.error += ": " + why;
    detail = r.error + "; log: " + log;
  } else if (task && failed_state(task->state) && !r.has_checkpoint) {
    state = "failed";
    r.status = Status::failed;
    r.error = fmt::format("slurm {} {}", task->id, task->state);
    detail = r.error + "; log: " + log;
  } else {
    state = "pending";
    detail = task ? fmt::format("slurm {} {}, not queued", task->id, task->state)
                  : std::string("not queued");
    detail += r.has_checkpoint ? "; " + checkpoint + ": resumes when run again"
                               : std::string("; not started");
  }
  return {std::to_string(r.index), state, r.point->folder.empty() ? "." : r.point->folder, detail};
}

// Replica groups whose replicas are all finished but whose combined files are missing or older
// than a replica's run.h5. While a replica's task is still in Slurm, that task is combining the
// group as it ends (combining counts those); otherwise their last task could not combine them,
// or a replica was run again. --status only looks, so it names them and the --point of a
// finished replica, which skips the run and combines its group.
int report_uncombined(const Sweep& sweep, SweepRunner& runner,
                      const std::map<int, TaskState>& tasks, int& combining) {
  int uncombined = 0;
  combining = 0;
  for (const ReplicaGroup& g : runner.groups()) {
    if (!needs_combining(g, sweep, [&](int i) { return runner.finished(i); })) continue;
    ++uncombined;
    const bool live = std::any_of(g.points.begin(), g.points.end(), [&](int i) {
      const auto t = tasks.find(i);
      return t != tasks.end() && (running_state(t->second.state) || queued_state(t->second.state));
    });
    combining += live;
    const std::string name = g.folder.empty() ? sweep.name : sweep.name + "/" + g.folder;
    if (live)
      fmt::print("gpf: {}: its {} replicas are finished; their last task is combining them\n", name,
                 g.points.size());
    else
      fmt::print(
          "gpf: {}: its {} replicas are finished but not combined; gpf sweep {} --out {} "
          "--point {} combines them\n",
          name, g.points.size(), shell_quote(sweep.path.string()),
          shell_quote(runner.out().string()), g.points.back());
  }
  return uncombined;
}

}  // namespace

int sweep_status(const Sweep& sweep, SweepRunner& runner) {
  const fs::path out = runner.out(), dir = slurm_dir(out);
  bool queried = false;
  const std::vector<ArrayRecord> arrays = read_arrays(out);
  const std::map<int, TaskState> tasks = task_states(arrays, queried);
  int counts[4] = {0, 0, 0, 0};  // done, running, pending, failed
  std::vector<Row> rows;
  for (PointRun& r : runner.runs()) {
    r.action = Action::none;
    const auto t = tasks.find(r.index);
    rows.push_back(point_row(r, t == tasks.end() ? nullptr : &t->second, dir));
    const std::string& state = rows.back().state;
    counts[state == "done" ? 0 : state == "running" ? 1 : state == "pending" ? 2 : 3]++;
  }
  std::size_t width = 0;
  for (const Row& row : rows) width = std::max(width, row.folder.size());
  fmt::print("gpf: sweep {} in {}: {} points: {} done, {} running, {} pending, {} failed{}\n",
             sweep.name, out.string(), rows.size(), counts[0], counts[1], counts[2], counts[3],
             queried || arrays.empty() ? "" : " (Slurm did not answer)");
  for (const Row& row : rows)
    fmt::print("{:>4}  {:<7}  {:<{}}  {}\n", row.index, row.state, row.folder, width, row.detail);
  int combining = 0;
  const int uncombined = report_uncombined(sweep, runner, tasks, combining);
  std::fflush(stdout);
  if (counts[0] == int(rows.size()))
    return uncombined == 0 ? kExitOk : uncombined == combining ? kExitInProgress : kExitFailure;
  // Without an answer from Slurm (controller down or busy), points it may still run are not
  // given up for: a loop that waits on exit status 4 goes on waiting.
  bool in_queue = !queried && !arrays.empty() && counts[3] == 0;
  for (const Row& row : rows) {
    const auto t = tasks.find(std::atoi(row.index.c_str()));
    if (row.state != "done" && t != tasks.end() &&
        (running_state(t->second.state) || queued_state(t->second.state)))
      in_queue = true;
  }
  return in_queue ? kExitInProgress : kExitFailure;
}

}  // namespace gpf::sweep
