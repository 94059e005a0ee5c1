#pragma once
// Internal to gpf sweep (src/cli/sweep_*.cpp): a sweep's points and what this invocation does
// with them, the local runner, the helpers for child processes, and what the Slurm and --status
// parts share.

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>
#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "cli/cli_error.hpp"
#include "cli/run_command.hpp"
#include "cli/sweep_command.hpp"
#include "cli/sweep_replicas.hpp"
#include "io/atomic_file.hpp"
#include "run/progress.hpp"
#include "run/run_job.hpp"
#include "run/stop_signal.hpp"
#include "scene/scene.hpp"
#include "scene/schema.hpp"

namespace gpf::sweep_detail {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

// Each point's child writes its stdout and stderr here, so that a failure can be read later and
// several runs never write over each other on the terminal.
constexpr char kLogName[] = "gpf.log";
// Why the point's last attempt failed, one line; written by gpf sweep (a local sweep or
// --point) when a point fails, removed when it is run again. gpf sweep --status reads it.
constexpr char kFailedName[] = "failed.txt";
// Copied from each finished point's summary.json into index.json: what one looks at first.
constexpr const char* kIndexedValues[] = {"collisions_per_particle",
                                          "collisions_per_second",
                                          "momentum_balance",
                                          "momentum_balance_err",
                                          "energy_balance",
                                          "energy_balance_err",
                                          "balances_steady",
                                          "Kn",
                                          "pressure_Z",
                                          "temperature"};
// Slurm's own default, for --dry-run where no scontrol answers.
constexpr int kDefaultMaxArraySize = 1001;

enum class Status { pending, running, finished, failed };
// What this invocation did with the point.
enum class Action { none, skipped, started, resumed, submitted, queued };

inline const char* status_name(Status s) {
  switch (s) {
    case Status::pending:
      return "pending";
    case Status::running:
      return "running";
    case Status::finished:
      return "finished";
    case Status::failed:
      return "failed";
  }
  return "?";
}

inline const char* action_name(Action a) {
  switch (a) {
    case Action::none:
      return "none";
    case Action::skipped:
      return "skipped";
    case Action::started:
      return "started";
    case Action::resumed:
      return "resumed";
    case Action::submitted:
      return "submitted";
    case Action::queued:
      return "queued";
  }
  return "?";
}

struct PointRun {
  const SweepPoint* point = nullptr;
  int index = 0;     // in sweep order, as --list numbers the points
  std::string name;  // "<sweep>/<folder>"
  fs::path dir;
  Status status = Status::pending;
  Action action = Action::none;
  pid_t pid = -1;
  Clock::time_point started{};
  double wall_seconds = 0;  // the run's own total (summary.json); this session's for a failure
  Json values = Json::object();
  Json units = Json::object();  // the units summary.json gives for values
  std::string error;
  bool conflict = false;        // the folder holds another scene's results or checkpoint
  bool has_checkpoint = false;  // of this point's scene
  bool stopped = false;         // this session's run was stopped by a signal (checkpointed)
  std::string slurm_id;         // "12_3" for --status
  std::string slurm_state;
};

// Helpers for the points and child processes (sweep_support.cpp, which says what each does).
std::string duration_text(double seconds);
Json parameter_json(const SweepValue& v);
std::string first_difference(const Json& want, const Json& have, const std::string& prefix = "");
std::string last_line(const fs::path& log);
std::string read_first_line(const fs::path& p);
std::string exit_text(int status);
std::string shell_quote(const std::string& s);
std::string id_list(const std::vector<int>& ids);
std::string utc_now();

pid_t spawn(const std::vector<std::string>& args, const fs::path& log);

struct Captured {
  bool started = false;  // false: the program was not found or could not run
  int status = -1;       // exit status; -1 if killed (also after the timeout)
  std::string out, err;
};

Captured capture(const std::vector<std::string>& args, double timeout);
std::string first_line_of(const std::string& text);
std::string command_text(const std::vector<std::string>& args);

// ---- the points ---------------------------------------------------------------------------

// One self-overwriting line on stderr with the sweep's totals, only for a person watching; it
// is cleared before every point line so that lines never interleave.
class StatusLine {
 public:
  explicit StatusLine(bool enabled) : enabled_(enabled) {}
  ~StatusLine() { clear(); }
  void draw(const std::string& text) {
    if (!enabled_) return;
    fmt::print(stderr, "\r\033[K{}", text);
    std::fflush(stderr);
    drawn_ = true;
  }
  void clear() {
    if (!drawn_) return;
    fmt::print(stderr, "\r\033[K");
    std::fflush(stderr);
    drawn_ = false;
  }

 private:
  bool enabled_;
  bool drawn_ = false;
};

class SweepRunner {
 public:
  SweepRunner(const SweepOptions& options, const Sweep& sweep, fs::path out)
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

  std::vector<PointRun>& runs() { return runs_; }
  std::vector<ReplicaGroup>& groups() { return groups_; }
  bool finished(int index) const { return runs_[std::size_t(index)].status == Status::finished; }
  const fs::path& out() const { return out_; }

  // Decides for every point whether it is done, to be resumed or to be started, before anything
  // runs. Returns the folders that hold another scene's results (then nothing may run).
  std::vector<std::string> survey() {
    std::vector<std::string> conflicts;
    for (PointRun& r : runs_) survey(r, conflicts);
    return conflicts;
  }

  void survey(PointRun& r, std::vector<std::string>& conflicts) {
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
      if (!have)
        return conflict(fmt::format("{} cannot be read as a gpf summary", summary.string()));
      if (*have != want)
        return conflict(fmt::format("{} holds the results of a different scene ({})",
                                    r.dir.string(),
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

  int run() {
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

  // Reads the key values of a finished point; false if its summary.json is unusable.
  bool read_values(PointRun& r) {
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

  void write_index() const {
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

  // The arguments of `gpf run` for the point: resume its checkpoint, or start it.
  std::vector<std::string> run_arguments(const PointRun& r) const {
    if (r.action == Action::resumed) return {"gpf", "run", "--resume", r.dir.string()};
    // --force: the point's folder is the sweep's own, and survey() refused any that holds
    // another scene's results or checkpoint; what is left there is this point's (a run killed
    // before its first checkpoint, or results whose run.h5 was removed).
    std::vector<std::string> args = {"gpf",   "run",          sweep_.path.string(),
                                     "--out", r.dir.string(), "--force"};
    for (const auto& o : r.point->scene.overrides) args.insert(args.end(), {"--set", o});
    return args;
  }

 private:
  bool launch(PointRun& r) {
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

  void fail(PointRun& r, const std::string& error) {
    r.status = Status::failed;
    r.error = error;
    try {
      write_file_atomically(r.dir / kFailedName, error + "\n");
    } catch (const std::exception&) {  // the error is reported either way
    }
  }

  void complete(PointRun& r, int status, int stop) {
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

  void report(const PointRun& r) {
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
      return r.values.contains(key) && r.values[key].is_number() ? r.values[key].get<double>()
                                                                 : NAN;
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

  std::string overall(Clock::time_point start, int running) const {
    int done = 0, failed = 0;
    for (const PointRun& r : runs_) {
      done += r.status == Status::finished;
      failed += r.status == Status::failed;
    }
    return fmt::format(
        "sweep {}: {}/{} done, {} running, {} failed, {} elapsed", sweep_.name, done, runs_.size(),
        running, failed,
        format_duration(std::chrono::duration<double>(Clock::now() - start).count()));
  }

  const SweepOptions& options_;
  const Sweep& sweep_;
  fs::path out_;
  StatusLine line_;
  std::vector<PointRun> runs_;
  std::vector<ReplicaGroup> groups_;
  std::size_t reported_ = 0;
};

// ---- --list and --point (sweep_command.cpp) ----------------------------------------------
int list_points(const Sweep& sweep);
int run_point(const SweepOptions& options, const Sweep& sweep, SweepRunner& runner, int index);

// ---- Slurm (sweep_slurm.cpp) -------------------------------------------------------------

fs::path slurm_dir(const fs::path& out);

// One job array this sweep submitted (DIR/slurm/jobs.json).
struct ArrayRecord {
  std::string job;  // the array's job id
  int offset = 0;   // task T runs point offset + T
  std::vector<int> points;
};
std::vector<ArrayRecord> read_arrays(const fs::path& out);

// What Slurm says of a point's task: "12_3", RUNNING, why it waits, where it runs.
struct TaskState {
  std::string id, state, reason, node, elapsed;
  int array = -1;  // position in jobs.json: the newest record of a point wins
};
bool running_state(const std::string& s);
bool queued_state(const std::string& s);
bool failed_state(const std::string& s);
std::map<int, TaskState> task_states(const std::vector<ArrayRecord>& arrays, bool& queried);
int submit_slurm(const SweepOptions& options, const Sweep& sweep, SweepRunner& runner);

// ---- --status (sweep_status.cpp) ---------------------------------------------------------
int sweep_status(const Sweep& sweep, SweepRunner& runner);

}  // namespace gpf::sweep_detail
