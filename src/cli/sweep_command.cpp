#include "cli/sweep_command.hpp"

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
#include "cli/sweep_replicas.hpp"
#include "io/atomic_file.hpp"
#include "run/progress.hpp"
#include "run/run_job.hpp"
#include "run/stop_signal.hpp"
#include "scene/scene.hpp"
#include "scene/schema.hpp"

extern char** environ;

namespace gpf {
namespace {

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

const char* status_name(Status s) {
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

const char* action_name(Action a) {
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

// Seconds for short runs, where "0:00" would say nothing; h:mm:ss beyond a minute.
std::string duration_text(double seconds) {
  return seconds < 60 ? fmt::format("{:.2g} s", seconds) : format_duration(seconds);
}

Json parameter_json(const SweepValue& v) {
  return std::visit([](const auto& x) { return Json(x); }, v.value);
}

// The first leaf where two scene JSONs differ, "system.area_fraction: 0.1 here, 0.2 there".
std::string first_difference(const Json& want, const Json& have, const std::string& prefix = "") {
  if (want.is_object() && have.is_object()) {
    for (const auto& [k, v] : want.items()) {
      const std::string key = prefix.empty() ? k : prefix + "." + k;
      if (!have.contains(k)) return key + " is missing from the stored run";
      const std::string d = first_difference(v, have[k], key);
      if (!d.empty()) return d;
    }
    return "";
  }
  if (want == have) return "";
  return fmt::format("{} = {} in this sweep, {} in the stored run", prefix, want.dump(),
                     have.dump());
}

std::string last_line(const fs::path& log) {
  std::ifstream in(log);
  std::string line, last;
  while (std::getline(in, line))
    if (line.find_first_not_of(" \t\r") != std::string::npos) last = line;
  if (last.rfind("gpf: error: ", 0) == 0) last = last.substr(12);
  if (last.size() > 400) last = last.substr(0, 397) + "...";
  return last;
}

std::string read_first_line(const fs::path& p) {
  std::ifstream in(p);
  std::string line;
  std::getline(in, line);
  return line;
}

std::string exit_text(int status) {
  if (WIFEXITED(status)) return fmt::format("exit status {}", WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return fmt::format("killed by signal {}", WTERMSIG(status));
  return "ended abnormally";
}

// A word for sh: as it is when it is safe, else in single quotes.
std::string shell_quote(const std::string& s) {
  const bool plain = !s.empty() && s.find_first_not_of(
                                       "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                       "0123456789_-.,/=:+@%") == std::string::npos;
  if (plain) return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// Slurm's list syntax for sorted task ids: "0-3,5,7-8".
std::string id_list(const std::vector<int>& ids) {
  std::string out;
  for (std::size_t i = 0; i < ids.size();) {
    std::size_t j = i;
    while (j + 1 < ids.size() && ids[j + 1] == ids[j] + 1) ++j;
    // Appended piece by piece: `"," + std::string` trips a false -Wrestrict in GCC 12.
    if (!out.empty()) out += ',';
    out += j == i ? std::to_string(ids[i]) : fmt::format("{}-{}", ids[i], ids[j]);
    i = j + 1;
  }
  return out;
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  ::gmtime_r(&t, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

// ---- child processes --------------------------------------------------------------------------

// Starts `gpf args...` (this very binary) with stdout and stderr appended to log and no stdin.
pid_t spawn(const std::vector<std::string>& args, const fs::path& log) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  // /proc/self/exe rather than argv[0]: the same build, wherever it was started from.
  const int rc = posix_spawn(&pid, "/proc/self/exe", &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw std::runtime_error(fmt::format("cannot start gpf: {}", std::strerror(rc)));
  return pid;
}

struct Captured {
  bool started = false;  // false: the program was not found or could not run
  int status = -1;       // exit status; -1 if killed (also after the timeout)
  std::string out, err;
};

// Runs a program found on PATH (sbatch, squeue, ...) with no stdin and returns what it wrote;
// kills it after timeout seconds, so that an unreachable controller does not hang gpf.
Captured capture(const std::vector<std::string>& args, double timeout) {
  Captured c;
  int out_pipe[2], err_pipe[2];
  if (::pipe2(out_pipe, O_CLOEXEC) != 0) return c;
  if (::pipe2(err_pipe, O_CLOEXEC) != 0) {
    ::close(out_pipe[0]), ::close(out_pipe[1]);
    return c;
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, out_pipe[1], 1);
  posix_spawn_file_actions_adddup2(&actions, err_pipe[1], 2);
  // The child gets the default dispositions, whatever gpf installed for itself.
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t defaults;
  sigemptyset(&defaults);
  for (int s : {SIGTERM, SIGINT, SIGUSR1}) sigaddset(&defaults, s);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGDEF);
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, argv[0], &actions, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  ::close(out_pipe[1]);
  ::close(err_pipe[1]);
  if (rc != 0) {
    ::close(out_pipe[0]), ::close(err_pipe[0]);
    return c;
  }
  c.started = true;
  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout);
  pollfd fds[2] = {{out_pipe[0], POLLIN, 0}, {err_pipe[0], POLLIN, 0}};
  int open_fds = 2;
  bool killed = false;
  while (open_fds > 0) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
    if (left <= 0) {
      ::kill(pid, SIGKILL);
      killed = true;
      break;
    }
    if (::poll(fds, 2, int(std::min<long long>(left, 1000))) < 0 && errno != EINTR) break;
    for (int k = 0; k < 2; ++k) {
      if (fds[k].fd < 0 || !(fds[k].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      char buffer[4096];
      const ssize_t n = ::read(fds[k].fd, buffer, sizeof buffer);
      if (n > 0) {
        (k == 0 ? c.out : c.err).append(buffer, std::size_t(n));
      } else if (n == 0 || errno != EINTR) {
        ::close(fds[k].fd);
        fds[k].fd = -1;
        --open_fds;
      }
    }
  }
  for (const pollfd& f : fds)
    if (f.fd >= 0) ::close(f.fd);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  c.status = !killed && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (killed) c.err += fmt::format("(no answer within {:.0f} s)", timeout);
  return c;
}

std::string first_line_of(const std::string& text) {
  std::string line = text.substr(0, text.find('\n'));
  while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
  return line;
}

std::string command_text(const std::vector<std::string>& args) {
  std::string s;
  for (const auto& a : args) {
    if (!s.empty()) s += ' ';
    s += shell_quote(a);
  }
  return s;
}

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

// ---- --list and --point -------------------------------------------------------------------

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
int run_point(const SweepOptions& options, const Sweep& sweep, SweepRunner& runner, int index) {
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
  RunOptions run;
  if (r.action == Action::resumed) {
    run.resume = r.dir;
  } else {
    run.scene = sweep.path;
    run.out = r.dir;
    run.overrides = r.point->scene.overrides;
  }
  run.quiet = options.quiet;
  run.command_line = command_text(args);
  const int status = run_command(run);
  if (status != kExitOk && status != kExitStopped) {
    const std::string why = last_run_error();
    try {
      write_file_atomically(r.dir / kFailedName, fmt::format("exit status {}{}{}\n", status,
                                                             why.empty() ? "" : ": ", why));
    } catch (const std::exception&) {
    }
  }
  return status == kExitOk ? combine_group_of(options, sweep, runner, index) : status;
}

// ---- Slurm ----------------------------------------------------------------------------------

// Where gpf sweep --slurm keeps its files: DIR/slurm/.
fs::path slurm_dir(const fs::path& out) {
  return out / "slurm";
}

// One job array this sweep submitted (DIR/slurm/jobs.json).
struct ArrayRecord {
  std::string job;  // the array's job id
  int offset = 0;   // task T runs point offset + T
  std::vector<int> points;
};

std::vector<ArrayRecord> read_arrays(const fs::path& out) {
  std::vector<ArrayRecord> arrays;
  std::ifstream in(slurm_dir(out) / "jobs.json");
  if (!in) return arrays;
  try {
    const Json j = Json::parse(in);
    for (const Json& a : j.at("arrays")) {
      ArrayRecord r;
      r.job = a.at("job").get<std::string>();
      r.offset = a.at("offset").get<int>();
      r.points = a.at("points").get<std::vector<int>>();
      arrays.push_back(std::move(r));
    }
  } catch (const Json::exception&) {
  }
  return arrays;
}

// What Slurm says of a point's task: "12_3", RUNNING, why it waits, where it runs.
struct TaskState {
  std::string id, state, reason, node, elapsed;
  int array = -1;  // position in jobs.json: the newest record of a point wins
};

bool running_state(const std::string& s) {
  return s == "RUNNING" || s == "CONFIGURING" || s == "COMPLETING" || s == "SIGNALING" ||
         s == "STAGE_OUT" || s == "RESIZING";
}
bool queued_state(const std::string& s) {
  return s == "PENDING" || s == "REQUEUED" || s == "REQUEUE_HOLD" || s == "REQUEUE_FED" ||
         s == "RESV_DEL_HOLD" || s == "SUSPENDED" || s == "STOPPED";
}
bool failed_state(const std::string& s) {
  return s == "FAILED" || s == "OUT_OF_MEMORY" || s == "NODE_FAIL" || s == "BOOT_FAIL";
}

// The state of every point's newest task, from squeue (ended tasks stay there for MinJobAge)
// and, for those it no longer knows, sacct where accounting is on. `queried` is false when
// neither command answered (no Slurm here).
std::map<int, TaskState> task_states(const std::vector<ArrayRecord>& arrays, bool& queried) {
  std::map<int, TaskState> states;
  queried = false;
  if (arrays.empty()) return states;
  std::map<std::string, int> array_of_job;
  for (std::size_t a = 0; a < arrays.size(); ++a) array_of_job[arrays[a].job] = int(a);
  const auto add = [&](const std::string& job, const std::string& task, TaskState t) {
    const auto a = array_of_job.find(job);
    if (a == array_of_job.end()) return;
    char* end = nullptr;
    const long k = std::strtol(task.c_str(), &end, 10);
    if (end == task.c_str() || *end != '\0') return;  // "[4-5%2]": pending, not split yet
    const int point = arrays[std::size_t(a->second)].offset + int(k);
    t.array = a->second;
    const auto old = states.find(point);
    if (old == states.end() || old->second.array <= t.array) states[point] = std::move(t);
  };
  // A SLURM_CONF that names no file (a local cluster that was stopped) makes every Slurm
  // command retry for a minute: no cluster to ask.
  if (const char* conf = std::getenv("SLURM_CONF"); conf && *conf && !fs::exists(conf))
    return states;
  // One query per array: squeue refuses a whole list when one of its ids has been purged.
  for (const ArrayRecord& a : arrays) {
    const Captured q = capture({"squeue", "--noheader", "--array", "--states=all",
                                "--jobs=" + a.job, "--format=%F|%K|%i|%T|%r|%N|%M"},
                               30);
    // An array Slurm has forgotten (MinJobAge) is an answer too: nothing of it is queued.
    if (q.started && q.status != 0 && q.err.find("Invalid job id") != std::string::npos) {
      queried = true;
      continue;
    }
    if (!q.started || q.status != 0) break;  // no Slurm here, or it does not answer
    queried = true;
    std::istringstream lines(q.out);
    std::string line;
    while (std::getline(lines, line)) {
      std::vector<std::string> f;
      std::stringstream fields(line);
      std::string x;
      while (std::getline(fields, x, '|')) f.push_back(x);
      if (f.size() < 7) continue;
      add(f[0], f[1], {f[2], f[3], f[4], f[5], f[6]});
    }
  }
  std::string jobs;
  for (const ArrayRecord& a : arrays) {
    if (!jobs.empty()) jobs += ',';
    jobs += a.job;
  }
  if (!queried) return states;
  const Captured acct = capture({"sacct", "--noheader", "--parsable2", "--allocations",
                                 "--jobs=" + jobs, "--format=JobID,State"},
                                30);
  if (acct.started && acct.status == 0) {
    queried = true;
    std::istringstream lines(acct.out);
    std::string line;
    while (std::getline(lines, line)) {
      const auto bar = line.find('|'), under = line.find('_');
      if (bar == std::string::npos || under == std::string::npos || under > bar) continue;
      const std::string job = line.substr(0, under), task = line.substr(under + 1, bar - under - 1);
      std::string state = line.substr(bar + 1);
      state = state.substr(0, state.find(' '));  // "CANCELLED by 0"
      const auto a = array_of_job.find(job);
      if (a == array_of_job.end()) continue;
      char* end = nullptr;
      const long k = std::strtol(task.c_str(), &end, 10);
      if (end == task.c_str() || *end != '\0') continue;
      const int point = arrays[std::size_t(a->second)].offset + int(k);
      if (states.count(point)) continue;  // squeue's view is the newer one
      add(job, task, {job + "_" + task, state, "", "", ""});
    }
  }
  return states;
}

// MaxArraySize of the cluster: array task ids must stay below it.
int max_array_size(bool dry_run) {
  const Captured c = capture({"scontrol", "show", "config"}, 30);
  if (c.started && c.status == 0) {
    std::istringstream lines(c.out);
    std::string line;
    while (std::getline(lines, line)) {
      if (line.rfind("MaxArraySize", 0) != 0) continue;
      const auto eq = line.find('=');
      if (eq == std::string::npos) break;
      const int n = std::atoi(line.c_str() + eq + 1);
      if (n > 0) return n;
      break;
    }
  }
  if (!dry_run) {
    const std::string why = c.started ? first_line_of(c.err) : "scontrol not found";
    fmt::print(stderr, "gpf: note: MaxArraySize unknown ({}); using Slurm's default, {}\n",
               why.empty() ? "no MaxArraySize in scontrol show config" : why, kDefaultMaxArraySize);
  }
  return kDefaultMaxArraySize;
}

std::string gpf_binary() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("gpf") : p.string();
}

// DIR/slurm/array.sh: the batch script of every array of this sweep. Task T of an array
// submitted with offset O runs `gpf sweep ... --point O+T`; SIGUSR1 from Slurm (--signal, ahead
// of the time limit) is passed on to gpf, which checkpoints and exits 3, and the task is put
// back in the queue to resume; SIGTERM (scancel, the limit itself) stops it without requeueing.
std::string array_script(const SweepOptions& options, const Sweep& sweep, const fs::path& out,
                         const std::string& first_array) {
  const fs::path dir = slurm_dir(out);
  std::vector<std::string> point_command = {gpf_binary(), "sweep", sweep.path.string(), "--out",
                                            out.string()};
  for (const auto& o : options.overrides) point_command.insert(point_command.end(), {"--set", o});
  std::string sbatch_lines = fmt::format(
      "#SBATCH --job-name={}\n"
      "#SBATCH --array={}\n"
      "#SBATCH --output={}\n"
      "#SBATCH --open-mode=append\n"
      "#SBATCH --ntasks=1 --cpus-per-task=1\n"
      "#SBATCH --signal=B:USR1@120\n"
      "#SBATCH --requeue\n",
      "gpf-" + sweep.name, first_array, (dir / "slurm-%A_%a.out").string());
  if (!options.sbatch.empty()) sbatch_lines += "#SBATCH " + options.sbatch + "\n";
  return fmt::format(
      R"(#!/bin/bash
# gpf sweep {name} on Slurm, written by gpf sweep --slurm (docs/cluster.md). Submitted as
#   sbatch --array=TASKS {script} OFFSET
# task T runs point OFFSET + T (gpf sweep --list numbers them) with gpf sweep --point; the
# #SBATCH --array below is the first array's.
{sbatch}
# Slurm sends SIGUSR1 to this shell 120 s before the time limit (--signal=B:USR1@120): it is
# passed on to gpf, which writes its checkpoint and exits with status 3, and the task goes back
# into the queue (--requeue) to resume the point. SIGTERM (scancel, or the limit itself) is
# passed on too, but then the task is not requeued: gpf sweep --slurm submits it again.
stop=""
pid=""
trap 'stop=USR1; [ -n "$pid" ] && kill -USR1 "$pid" 2>/dev/null' USR1
trap 'stop=TERM; [ -n "$pid" ] && kill -TERM "$pid" 2>/dev/null' TERM

point=$(( ${{1:-0}} + SLURM_ARRAY_TASK_ID ))
log={log_dir}/point-$point.log
note() {{ echo "gpf array: $(date '+%Y-%m-%d %H:%M:%S') point $point, task ${{SLURM_ARRAY_JOB_ID}}_${{SLURM_ARRAY_TASK_ID}} (job $SLURM_JOB_ID, restart ${{SLURM_RESTART_COUNT:-0}}) on $(hostname -s): $*" >>"$log"; }}
note "start"
{command} --point "$point" >>"$log" 2>&1 &
pid=$!
[ -n "$stop" ] && kill -"$stop" "$pid" 2>/dev/null
while kill -0 "$pid" 2>/dev/null; do wait "$pid"; done
wait "$pid"
status=$?
echo "$status" >{log_dir}/point-$point.exit
if [ "$status" -ne 0 ] && [ "$stop" = USR1 ]; then
  note "stopped by SIGUSR1 (exit status $status); requeueing"
  # The task's own id: the last task's job id is also the whole array's.
  scontrol requeue "${{SLURM_ARRAY_JOB_ID}}_${{SLURM_ARRAY_TASK_ID}}" >>"$log" 2>&1 ||
    note "requeue refused: gpf sweep --slurm submits the point again"
else
  note "exit status $status"
fi
exit "$status"
)",
      fmt::arg("name", sweep.name), fmt::arg("script", (dir / "array.sh").string()),
      fmt::arg("sbatch", sbatch_lines), fmt::arg("log_dir", shell_quote(dir.string())),
      fmt::arg("command", command_text(point_command)));
}

int submit_slurm(const SweepOptions& options, const Sweep& sweep, SweepRunner& runner) {
  const fs::path out = runner.out(), dir = slurm_dir(out);
  if (options.sbatch.find('\n') != std::string::npos) {
    print_error("--sbatch: the options must be on one line");
    return kExitUsage;
  }
  // Points with a live task are not submitted twice: two runs of one folder would clash.
  const std::vector<ArrayRecord> previous = read_arrays(out);
  bool queried = false;
  const std::map<int, TaskState> tasks = task_states(previous, queried);
  std::vector<int> todo;
  int unreadable = 0;  // points with a checkpoint that cannot be resumed: not submitted
  for (PointRun& r : runner.runs()) {
    const auto t = tasks.find(r.index);
    if (r.status == Status::finished) continue;
    if (r.status == Status::failed) {
      print_error(fmt::format("{}: {}", r.name, r.error));
      ++unreadable;
      continue;
    }
    if (t != tasks.end() && (running_state(t->second.state) || queued_state(t->second.state))) {
      r.action = Action::queued;
      r.slurm_id = t->second.id;
      r.slurm_state = t->second.state;
      if (running_state(t->second.state)) r.status = Status::running;
      continue;
    }
    todo.push_back(r.index);
  }
  int queued = 0, finished = 0;
  for (const PointRun& r : runner.runs()) {
    queued += r.action == Action::queued;
    finished += r.status == Status::finished;
  }

  const int max_size = max_array_size(options.dry_run);
  struct Chunk {
    int offset;
    std::vector<int> points, tasks;
    std::string array;  // --array=...
  };
  std::vector<Chunk> chunks;
  for (int p : todo) {
    const int offset = p / max_size * max_size;
    if (chunks.empty() || chunks.back().offset != offset) chunks.push_back({offset, {}, {}, {}});
    chunks.back().points.push_back(p);
    chunks.back().tasks.push_back(p - offset);
  }
  for (Chunk& c : chunks)
    c.array = id_list(c.tasks) + (options.throttle > 0 ? fmt::format("%{}", options.throttle) : "");

  try {
    fs::create_directories(dir);
    const fs::path script = dir / "array.sh";
    write_file_atomically(
        script, array_script(options, sweep, out, chunks.empty() ? "0" : chunks.front().array));
    fs::permissions(script, fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec,
                    fs::perm_options::add);
  } catch (const std::exception& e) {
    print_error(e.what());
    return kExitFailure;
  }
  const fs::path script = dir / "array.sh";
  if (chunks.empty()) {
    runner.write_index();
    fmt::print(
        "gpf: sweep {}: nothing to submit ({} of {} points finished, {} queued or running)\n",
        sweep.name, finished, runner.runs().size(), queued);
    return kExitOk;
  }
  // Several arrays with a throttle run one after the other, so that K tasks at a time holds for
  // the sweep, not for each array.
  const auto sbatch_args = [&](const Chunk& c, const std::string& after) {
    std::vector<std::string> a = {"sbatch", "--parsable", "--array=" + c.array};
    if (!after.empty()) a.push_back("--dependency=afterany:" + after);
    a.insert(a.end(), {script.string(), std::to_string(c.offset)});
    return a;
  };
  if (options.dry_run) {
    for (PointRun& r : runner.runs())
      if (std::find(todo.begin(), todo.end(), r.index) != todo.end()) r.action = Action::none;
    runner.write_index();
    fmt::print("gpf: sweep {}: wrote {}; not submitted (--dry-run). To submit {} point(s):\n",
               sweep.name, script.string(), todo.size());
    std::string after;
    for (std::size_t k = 0; k < chunks.size(); ++k) {
      fmt::print("  {}\n", command_text(sbatch_args(chunks[k], after)));
      if (options.throttle > 0) after = "<job id of the line above>";
    }
    return kExitOk;
  }

  std::vector<ArrayRecord> submitted = previous;
  std::string after;
  bool sbatch_failed = false;
  for (const Chunk& c : chunks) {
    const std::vector<std::string> args = sbatch_args(c, after);
    const Captured s = capture(args, 120);
    const std::string id = first_line_of(s.out).substr(0, first_line_of(s.out).find(';'));
    if (!s.started || s.status != 0 || id.empty() ||
        id.find_first_not_of("0123456789") != std::string::npos) {
      print_error(fmt::format(
          "{} failed: {}", command_text(args),
          !s.started ? "sbatch not found (Debian: slurm-client); --dry-run writes the script "
                       "without it"
          : first_line_of(s.err).empty() ? fmt::format("exit status {}", s.status)
                                         : first_line_of(s.err)));
      sbatch_failed = true;
      break;
    }
    submitted.push_back({id, c.offset, c.points});
    for (int p : c.points) {
      PointRun& r = runner.runs()[std::size_t(p)];
      r.action = Action::submitted;
      r.slurm_id = fmt::format("{}_{}", id, p - c.offset);
      r.slurm_state = "PENDING";
      std::error_code ignored;
      fs::remove(dir / fmt::format("point-{}.exit", p), ignored);
    }
    fmt::print("gpf: submitted job array {} (tasks {}) for point(s) {} of sweep {}\n", id, c.array,
               id_list(c.points), sweep.name);
    std::fflush(stdout);
    if (options.throttle > 0) after = id;
  }
  Json arrays = Json::array();
  for (const ArrayRecord& a : submitted)
    arrays.push_back({{"job", a.job}, {"offset", a.offset}, {"points", a.points}});
  try {
    if (submitted.size() > previous.size())
      write_file_atomically(dir / "jobs.json",
                            Json({{"updated", utc_now()}, {"arrays", arrays}}).dump(2) + "\n");
    runner.write_index();
  } catch (const std::exception& e) {
    print_error(e.what());
    return kExitFailure;
  }
  if (sbatch_failed) return kExitFailure;
  if (!options.quiet)
    fmt::print(
        "gpf: sweep {}: {} point(s) submitted, {} finished, {} already queued; watch with: "
        "gpf sweep {} --out {} --status\n",
        sweep.name, todo.size(), finished, queued, shell_quote(sweep.path.string()),
        shell_quote(out.string()));
  return unreadable ? kExitFailure : kExitOk;
}

// ---- --status -------------------------------------------------------------------------------

// An array task's exit status (DIR/slurm/point-I.exit) that leaves the point to be resumed:
// done (the point is then finished), stopped with a checkpoint, or killed by a stop signal or
// by Slurm's SIGKILL after a time limit. Anything else is a failure.
bool stopped_exit(int status) {
  if (status == kExitOk || status == kExitStopped) return true;
  const int signal = status - 128;
  return signal == SIGTERM || signal == SIGINT || signal == SIGUSR1 || signal == SIGKILL;
}

std::string age_text(const fs::path& p) {
  std::error_code ec;
  const auto t = fs::last_write_time(p, ec);
  if (ec) return "?";
  const double s = std::chrono::duration<double>(fs::file_time_type::clock::now() - t).count();
  return format_duration(std::max(0.0, s));
}

int sweep_status(const Sweep& sweep, SweepRunner& runner) {
  const fs::path out = runner.out(), dir = slurm_dir(out);
  runner.survey();
  // Groups whose last task could not combine them (or whose replicas were rerun) are combined
  // here, so that --status leaves every finished group's combined.h5 in place.
  const int uncombined = combine_finished_groups(
      runner.groups(), sweep, [&](int i) { return runner.finished(i); }, false);
  bool queried = false;
  const std::map<int, TaskState> tasks = task_states(read_arrays(out), queried);
  int counts[4] = {0, 0, 0, 0};  // done, running, pending, failed
  std::vector<std::array<std::string, 4>> rows;
  for (PointRun& r : runner.runs()) {
    r.action = Action::none;
    std::string state, detail;
    const auto t = tasks.find(r.index);
    const TaskState* task = t == tasks.end() ? nullptr : &t->second;
    if (task) r.slurm_id = task->id, r.slurm_state = task->state;
    const std::string checkpoint =
        r.has_checkpoint
            ? fmt::format("checkpoint written {} ago", age_text(r.dir / "checkpoint.gpf"))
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
    counts[state == "done" ? 0 : state == "running" ? 1 : state == "pending" ? 2 : 3]++;
    rows.push_back(
        {std::to_string(r.index), state, r.point->folder.empty() ? "." : r.point->folder, detail});
  }
  std::size_t width = 0;
  for (const auto& row : rows) width = std::max(width, row[2].size());
  fmt::print("gpf: sweep {} in {}: {} points: {} done, {} running, {} pending, {} failed{}\n",
             sweep.name, out.string(), rows.size(), counts[0], counts[1], counts[2], counts[3],
             queried                    ? ""
             : read_arrays(out).empty() ? ""
                                        : " (Slurm did not answer)");
  for (const auto& row : rows)
    fmt::print("{:>4}  {:<7}  {:<{}}  {}\n", row[0], row[1], row[2], width, row[3]);
  std::fflush(stdout);
  std::error_code ec;
  if (fs::is_directory(out, ec)) try {
      runner.write_index();
    } catch (const std::exception& e) {
      print_error(e.what());
    }
  if (counts[0] == int(rows.size())) return uncombined ? kExitFailure : kExitOk;
  // Without an answer from Slurm (controller down or busy), points it may still run are not
  // given up for: a loop that waits on exit status 4 goes on waiting.
  bool in_queue = !queried && !read_arrays(out).empty() && counts[3] == 0;
  for (const auto& row : rows) {
    const int i = std::atoi(row[0].c_str());
    const auto t = tasks.find(i);
    if (row[1] != "done" && t != tasks.end() &&
        (running_state(t->second.state) || queued_state(t->second.state)))
      in_queue = true;
  }
  return in_queue ? kExitInProgress : kExitFailure;
}

}  // namespace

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
  try {
    if (options.status) return sweep_status(sweep, runner);
    if (options.point) return run_point(options, sweep, runner, *options.point);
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
        fmt::format("refusing to run the sweep {} into {}: use another --out, or delete "
                    "the folders named above",
                    sweep.name, out.string()));
    return kExitUsage;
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

}  // namespace gpf
