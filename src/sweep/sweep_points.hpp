#pragma once
// A sweep's points as this invocation sees them: where each one's folder is, what state it is
// in, what was done with it, and the files a point's folder holds besides the run's own.
#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "scene/scene.hpp"

namespace gpf::sweep {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

// Each point's child writes its stdout and stderr here, so that a failure can be read later and
// several runs never write over each other on the terminal.
inline constexpr char kLogName[] = "gpf.log";
// Why the point's last attempt failed, one line; written by gpf sweep (a local sweep or
// --point) when a point fails, removed when it is run again. gpf sweep --status reads it.
inline constexpr char kFailedName[] = "failed.txt";
// Copied from each finished point's summary.json into index.json: what one looks at first.
inline constexpr const char* kIndexedValues[] = {"collisions_per_particle",
                                                 "collisions_per_second",
                                                 "momentum_balance",
                                                 "momentum_balance_err",
                                                 "energy_balance",
                                                 "energy_balance_err",
                                                 "balances_steady",
                                                 "Kn",
                                                 "pressure_Z",
                                                 "temperature"};

enum class Status { pending, running, finished, failed };
// What this invocation did with the point.
enum class Action { none, skipped, started, resumed, submitted, queued };

const char* status_name(Status s);
const char* action_name(Action a);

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
std::string duration_text(double seconds);
// A swept value as index.json writes it: a number, a boolean or a string.
Json parameter_json(const SweepValue& v);
// The first leaf where two scene JSONs differ, "system.area_fraction = 0.1 in this sweep, 0.2
// in the stored run"; "" if none.
std::string first_difference(const Json& want, const Json& have, const std::string& prefix = "");

}  // namespace gpf::sweep
