#include "sweep/sweep_runner.hpp"

#include <signal.h>
#include <sys/wait.h>

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <thread>

#include "io/atomic_file.hpp"
#include "run/progress.hpp"
#include "run/run_job.hpp"
#include "run/stop_signal.hpp"
#include "scene/schema.hpp"
#include "sweep/child_process.hpp"

namespace gpf::sweep {

void StatusLine::draw(const std::string& text) {
  if (!enabled_) return;
  fmt::print(stderr, "\r\033[K{}", text);
  std::fflush(stderr);
  drawn_ = true;
}

void StatusLine::clear() {
  if (!drawn_) return;
  fmt::print(stderr, "\r\033[K");
  std::fflush(stderr);
  drawn_ = false;
}

SweepRunner::SweepRunner(const SweepOptions& options, const Sweep& sweep, fs::path out)
    : options_(options),
      sweep_(sweep),
      out_(std::move(out)),
      line_(Progress::wanted(options.quiet)) {
  int index = 0;
  for (const SweepPoint& p : sweep.points) {
    PointRun r;
    r.point = &p;
    r.index = index++;
    r.name = p.folder.empty() ? sweep.name : sweep.name + "/" + p.folder;
    r.dir = p.folder.empty() ? out_ : out_ / p.folder;
    runs_.push_back(std::move(r));
  }
  groups_ = replica_groups(sweep, out_);
}

std::vector<std::string> SweepRunner::survey() {
  std::vector<std::string> conflicts;
  for (PointRun& r : runs_) survey(r, conflicts);
  return conflicts;
}

void SweepRunner::survey(PointRun& r, std::vector<std::string>& conflicts) {
  const std::string want = schema::scene_identity(r.point->scene);
  const fs::path summary = r.dir / "summary.json", checkpoint = r.dir / "checkpoint.gpf";
  std::error_code ec;
  const auto conflict = [&](std::string what) {
    r.conflict = true;
    r.status = Status::failed;
    r.error = what;
    conflicts.push_back(std::move(what));
  };
  if (fs::exists(summary, ec)) {
    const auto have = schema::stored_scene_identity(summary);
    if (!have) return conflict(fmt::format("{} cannot be read as a gpf summary", summary.string()));
    if (*have != want)
      return conflict(fmt::format("{} holds the results of a different scene ({})", r.dir.string(),
                                  first_difference(Json::parse(want), Json::parse(*have))));
    if (fs::exists(r.dir / "run.h5", ec) && !fs::exists(checkpoint, ec)) {
      r.status = Status::finished;
      r.action = Action::skipped;
      read_values(r);
      return;
    }
  }
  if (fs::exists(checkpoint, ec)) {
    try {
      const std::string have = schema::scene_identity(RunJob::checkpoint_scene(r.dir));
      if (have != want)
        return conflict(fmt::format("{} holds a checkpoint of a different scene ({})",
                                    r.dir.string(),
                                    first_difference(Json::parse(want), Json::parse(have))));
      r.action = Action::resumed;
      r.has_checkpoint = true;
    } catch (const std::exception& e) {
      // Only this point is lost; the others can still run.
      r.status = Status::failed;
      r.error =
          fmt::format("{}; delete {} to start the point again", e.what(), checkpoint.string());
    }
  } else {
    r.action = Action::started;
  }
}

int SweepRunner::run() {
  install_stop_handlers();
  const auto start = Clock::now();
  int jobs = options_.jobs > 0 ? options_.jobs : int(std::thread::hardware_concurrency());
  jobs = std::max(jobs, 1);
  std::vector<PointRun*> queue;
  for (PointRun& r : runs_) {
    if (r.status == Status::finished || r.status == Status::failed) report(r);
    if (r.status == Status::pending) queue.push_back(&r);
  }
  write_index();
  std::size_t next = 0;
  int running = 0;
  int stop = 0;  // the signal that stops the sweep: no new points, the running ones checkpoint
  auto last_draw = Clock::now() - std::chrono::seconds(1);
  while ((next < queue.size() && !stop) || running > 0) {
    if (!stop && (stop = stop_signal())) {
      // Children on the terminal got a Ctrl-C themselves; `kill` or a batch system signals
      // only this process, so it passes the signal on.
      for (const PointRun& r : runs_)
        if (r.status == Status::running) ::kill(r.pid, stop);
    }
    while (!stop && running < jobs && next < queue.size()) {
      if (launch(*queue[next++])) ++running;
      write_index();
    }
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, WNOHANG);
    if (pid > 0) {
      for (PointRun& r : runs_)
        if (r.status == Status::running && r.pid == pid) {
          complete(r, status, stop);
          --running;
          write_index();
          break;
        }
    } else if (pid == 0 || errno == EINTR) {
      if (Clock::now() - last_draw > std::chrono::milliseconds(500)) {
        line_.draw(overall(start, running));
        last_draw = Clock::now();
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    } else {
      throw std::runtime_error(fmt::format("waiting for the runs: {}", std::strerror(errno)));
    }
  }
  line_.clear();
  int failed = 0, skipped = 0, stopped = 0, unstarted = 0;
  for (const PointRun& r : runs_) {
    failed += r.status == Status::failed;
    skipped += r.action == Action::skipped;
    stopped += r.stopped;
    unstarted += r.status == Status::pending && !r.stopped;
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  int uncombined = 0;
  if (!stop) {
    uncombined = combine_finished_groups(
        groups_, sweep_, [&](int i) { return finished(i); }, options_.quiet);
    write_index();
  }
  if (stop) {
    fmt::print(stderr,
               "gpf: sweep {} stopped by {} after {}: {} point(s) checkpointed, {} not started, "
               "{} failed; the same command resumes them\n",
               sweep_.name, stop_signal_name(stop), duration_text(seconds), stopped, unstarted,
               failed);
    return kExitStopped;
  }
  if (!options_.quiet)
    fmt::print("gpf: sweep {}: {} points, {} run, {} skipped, {} failed in {}; wrote {}\n",
               sweep_.name, runs_.size(), int(runs_.size()) - skipped - failed, skipped, failed,
               duration_text(seconds), (out_ / "index.json").string());
  return failed || uncombined ? kExitFailure : kExitOk;
}

bool SweepRunner::read_values(PointRun& r) {
  std::ifstream in(r.dir / "summary.json");
  if (!in) return false;
  try {
    const Json j = Json::parse(in);
    r.values = Json::object();
    r.units = Json::object();
    for (const char* key : kIndexedValues)
      if (j.contains(key)) {
        r.values[key] = j[key];
        if (j.contains("units") && j["units"].contains(key)) r.units[key] = j["units"][key];
      }
    if (j.contains("steady_state") && j["steady_state"].contains("reached"))
      r.values["steady_state_reached"] = j["steady_state"]["reached"];
    r.wall_seconds = j.value("wall_seconds", 0.0);
    return true;
  } catch (const Json::exception&) {
    return false;
  }
}

void SweepRunner::write_index() const {
  Json points = Json::array();
  Json units = Json::object();  // of the values copied from summary.json, as it gives them
  for (const PointRun& r : runs_) {
    for (const auto& [k, v] : r.units.items()) units[k] = v;
    Json parameters = Json::object();
    for (const auto& [key, value] : r.point->parameters) parameters[key] = parameter_json(value);
    Json p = {{"name", r.name},
              {"folder", r.point->folder.empty() ? "." : r.point->folder},
              {"parameters", parameters},
              {"status", status_name(r.status)},
              {"action", action_name(r.action)},
              {"wall_seconds", r.status == Status::finished || r.status == Status::failed
                                   ? Json(r.wall_seconds)
                                   : Json(nullptr)}};
    if (r.point->replica >= 0) {
      p["replica_of"] = r.point->replica_of.empty() ? "." : r.point->replica_of;
      p["seed"] = r.point->scene.engine.seed;
    }
    for (const auto& [k, v] : r.values.items()) p[k] = v;
    if (r.status == Status::failed) p["error"] = r.error;
    if (!r.slurm_id.empty()) p["slurm"] = {{"task", r.slurm_id}, {"state", r.slurm_state}};
    points.push_back(std::move(p));
  }
  Json index = {{"name", sweep_.name},
                {"scene", sweep_.path.string()},
                {"overrides", options_.overrides},
                {"keys", sweep_.keys},
                {"order", "cartesian product: the first key varies slowest, the last fastest"},
                {"units", std::move(units)},
                {"points", std::move(points)}};
  if (sweep_.replicas > 1) {
    index["replicas"] = sweep_.replicas;
    index["replica_groups"] =
        replica_groups_json(groups_, sweep_, [&](int i) { return finished(i); });
  }
  write_file_atomically(out_ / "index.json", index.dump(2) + "\n");
}

std::vector<std::string> SweepRunner::run_arguments(const PointRun& r) const {
  if (r.action == Action::resumed) return {"gpf", "run", "--resume", r.dir.string()};
  // --force: the point's folder is the sweep's own, and survey() refused any that holds
  // another scene's results or checkpoint; what is left there is this point's (a run killed
  // before its first checkpoint, or results whose run.h5 was removed).
  std::vector<std::string> args = {"gpf",   "run",          sweep_.path.string(),
                                   "--out", r.dir.string(), "--force"};
  for (const auto& o : r.point->scene.overrides) args.insert(args.end(), {"--set", o});
  return args;
}

bool SweepRunner::launch(PointRun& r) {
  r.started = Clock::now();
  const std::vector<std::string> args = run_arguments(r);
  try {
    fs::create_directories(r.dir);
    std::error_code ignored;
    fs::remove(r.dir / kFailedName, ignored);
    {
      std::ofstream log(r.dir / kLogName, std::ios::app);
      log << "gpf sweep: " << command_text(args) << "\n";
    }
    r.pid = spawn(args, r.dir / kLogName);
    r.status = Status::running;
    return true;
  } catch (const std::exception& e) {
    fail(r, e.what());
    report(r);
    return false;
  }
}

void SweepRunner::fail(PointRun& r, const std::string& error) {
  r.status = Status::failed;
  r.error = error;
  try {
    write_file_atomically(r.dir / kFailedName, error + "\n");
  } catch (const std::exception&) {  // the error is reported either way
  }
}

void SweepRunner::complete(PointRun& r, int status, int stop) {
  const double session = std::chrono::duration<double>(Clock::now() - r.started).count();
  const bool stopped_by_signal =
      stop && WIFSIGNALED(status) &&
      (WTERMSIG(status) == SIGTERM || WTERMSIG(status) == SIGINT || WTERMSIG(status) == SIGUSR1);
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0 && read_values(r)) {
    r.status = Status::finished;
  } else if ((WIFEXITED(status) && WEXITSTATUS(status) == kExitStopped) || stopped_by_signal) {
    // Checkpointed (or killed before it could be): the next sweep resumes it.
    r.status = Status::pending;
    r.stopped = true;
    r.wall_seconds = session;
  } else {
    r.wall_seconds = session;
    const std::string why = last_line(r.dir / kLogName);
    fail(r, fmt::format("{}{}{}", exit_text(status), why.empty() ? "" : ": ", why));
  }
  report(r);
}

void SweepRunner::report(const PointRun& r) {
  ++reported_;
  line_.clear();
  const std::string counter = fmt::format("[{}/{}]", reported_, runs_.size());
  if (r.status == Status::failed) {
    fmt::print(stderr, "gpf: error: {} {}: failed: {}; log: {}\n", counter, r.name, r.error,
               (r.dir / kLogName).string());
    return;
  }
  if (options_.quiet) return;
  const auto number = [&](const char* key) {
    return r.values.contains(key) && r.values[key].is_number() ? r.values[key].get<double>() : NAN;
  };
  if (r.action == Action::skipped) {
    fmt::print("gpf: {} {}: already finished, skipped\n", counter, r.name);
  } else if (r.stopped) {
    fmt::print("gpf: {} {}: stopped after {} with a checkpoint\n", counter, r.name,
               duration_text(r.wall_seconds));
  } else {
    fmt::print("gpf: {} {}: {} in {}, {:.3g} collisions/s, momentum balance {:.4f} +- {:.4f}\n",
               counter, r.name, r.action == Action::resumed ? "resumed and finished" : "finished",
               duration_text(r.wall_seconds), number("collisions_per_second"),
               number("momentum_balance"), number("momentum_balance_err"));
  }
  std::fflush(stdout);
}

std::string SweepRunner::overall(Clock::time_point start, int running) const {
  int done = 0, failed = 0;
  for (const PointRun& r : runs_) {
    done += r.status == Status::finished;
    failed += r.status == Status::failed;
  }
  return fmt::format("sweep {}: {}/{} done, {} running, {} failed, {} elapsed", sweep_.name, done,
                     runs_.size(), running, failed,
                     format_duration(std::chrono::duration<double>(Clock::now() - start).count()));
}

}  // namespace gpf::sweep
