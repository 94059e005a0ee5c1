#include "cli/sweep_command.hpp"

#include "scene/schema.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <thread>

#include "cli/cli_error.hpp"
#include "cli/run_command.hpp"
#include "io/atomic_file.hpp"
#include "run/progress.hpp"
#include "run/run_job.hpp"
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
// Copied from each finished point's summary.json into index.json: what one looks at first.
constexpr const char* kIndexedValues[] = {"collisions_per_particle",
                                          "collisions_per_second",
                                          "momentum_balance",
                                          "momentum_balance_err",
                                          "energy_balance",
                                          "energy_balance_err",
                                          "Kn",
                                          "pressure_Z",
                                          "temperature"};

enum class Status { pending, running, finished, failed };
// What this invocation did with the point.
enum class Action { none, skipped, started, resumed };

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
  }
  return "?";
}

struct PointRun {
  const SweepPoint* point = nullptr;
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

std::string exit_text(int status) {
  if (WIFEXITED(status)) return fmt::format("exit status {}", WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return fmt::format("killed by signal {}", WTERMSIG(status));
  return "ended abnormally";
}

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
    for (const SweepPoint& p : sweep.points) {
      PointRun r;
      r.point = &p;
      r.name = p.folder.empty() ? sweep.name : sweep.name + "/" + p.folder;
      r.dir = p.folder.empty() ? out_ : out_ / p.folder;
      runs_.push_back(std::move(r));
    }
  }

  // Decides for every point whether it is done, to be resumed or to be started, before anything
  // runs. Returns the folders that hold another scene's results (then nothing may run).
  std::vector<std::string> survey() {
    std::vector<std::string> conflicts;
    for (PointRun& r : runs_) {
      const std::string want = schema::scene_identity(r.point->scene);
      const fs::path summary = r.dir / "summary.json", checkpoint = r.dir / "checkpoint.gpf";
      std::error_code ec;
      if (fs::exists(summary, ec)) {
        const auto have = schema::stored_scene_identity(summary);
        if (!have) {
          conflicts.push_back(fmt::format("{} cannot be read as a gpf summary", summary.string()));
          continue;
        }
        if (*have != want) {
          conflicts.push_back(fmt::format("{} holds the results of a different scene ({})",
                                          r.dir.string(),
                                          first_difference(Json::parse(want), Json::parse(*have))));
          continue;
        }
        if (fs::exists(r.dir / "run.h5", ec) && !fs::exists(checkpoint, ec)) {
          r.status = Status::finished;
          r.action = Action::skipped;
          read_values(r);
          continue;
        }
      }
      if (fs::exists(checkpoint, ec)) {
        try {
          const std::string have = schema::scene_identity(RunJob::checkpoint_scene(r.dir));
          if (have != want) {
            conflicts.push_back(
                fmt::format("{} holds a checkpoint of a different scene ({})", r.dir.string(),
                            first_difference(Json::parse(want), Json::parse(have))));
            continue;
          }
          r.action = Action::resumed;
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
    return conflicts;
  }

  int run() {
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
    auto last_draw = Clock::now() - std::chrono::seconds(1);
    while (next < queue.size() || running > 0) {
      while (running < jobs && next < queue.size()) {
        if (launch(*queue[next++])) ++running;
        write_index();
      }
      int status = 0;
      const pid_t pid = ::waitpid(-1, &status, WNOHANG);
      if (pid > 0) {
        for (PointRun& r : runs_)
          if (r.status == Status::running && r.pid == pid) {
            complete(r, status);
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
    int failed = 0, skipped = 0;
    for (const PointRun& r : runs_) {
      failed += r.status == Status::failed;
      skipped += r.action == Action::skipped;
    }
    if (!options_.quiet)
      fmt::print("gpf: sweep {}: {} points, {} run, {} skipped, {} failed in {}; wrote {}\n",
                 sweep_.name, runs_.size(), int(runs_.size()) - skipped - failed, skipped, failed,
                 duration_text(std::chrono::duration<double>(Clock::now() - start).count()),
                 (out_ / "index.json").string());
    return failed ? kExitFailure : kExitOk;
  }

 private:
  bool launch(PointRun& r) {
    r.started = Clock::now();
    std::vector<std::string> args;
    if (r.action == Action::resumed) {
      args = {"gpf", "run", "--resume", r.dir.string(), "--quiet"};
    } else {
      args = {"gpf", "run", sweep_.path.string(), "--out", r.dir.string(), "--quiet"};
      for (const auto& o : r.point->scene.overrides) args.insert(args.end(), {"--set", o});
    }
    try {
      fs::create_directories(r.dir);
      {
        std::ofstream log(r.dir / kLogName, std::ios::app);
        std::string command;
        for (const auto& a : args) command += (command.empty() ? "" : " ") + a;
        log << "gpf sweep: " << command << "\n";
      }
      r.pid = spawn(args, r.dir / kLogName);
      r.status = Status::running;
      return true;
    } catch (const std::exception& e) {
      r.status = Status::failed;
      r.error = e.what();
      report(r);
      return false;
    }
  }

  void complete(PointRun& r, int status) {
    const double session = std::chrono::duration<double>(Clock::now() - r.started).count();
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0 && read_values(r)) {
      r.status = Status::finished;
    } else {
      r.status = Status::failed;
      r.wall_seconds = session;
      const std::string why = last_line(r.dir / kLogName);
      r.error = fmt::format("{}{}{}", exit_text(status), why.empty() ? "" : ": ", why);
    }
    report(r);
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
      for (const auto& [k, v] : r.values.items()) p[k] = v;
      if (r.status == Status::failed) p["error"] = r.error;
      points.push_back(std::move(p));
    }
    const Json index = {
        {"name", sweep_.name},
        {"scene", sweep_.path.string()},
        {"overrides", options_.overrides},
        {"keys", sweep_.keys},
        {"order", "cartesian product: the first key varies slowest, the last fastest"},
        {"units", std::move(units)},
        {"points", std::move(points)}};
    write_file_atomically(out_ / "index.json", index.dump(2) + "\n");
  }

  const SweepOptions& options_;
  const Sweep& sweep_;
  fs::path out_;
  StatusLine line_;
  std::vector<PointRun> runs_;
  std::size_t reported_ = 0;
};

}  // namespace

int sweep_command(const SweepOptions& options) {
  Sweep sweep;
  try {
    sweep = load_sweep(options.scene, options.overrides);
  } catch (const SceneError& e) {
    print_error(e.what());
    return kExitUsage;
  }
  const fs::path out = options.out.empty() ? fs::path("renders") / sweep.name : options.out;
  SweepRunner runner(options, sweep, out);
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
    return runner.run();
  } catch (const std::exception& e) {
    print_error(e.what());
    return kExitFailure;
  }
}

}  // namespace gpf
