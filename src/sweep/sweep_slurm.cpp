#include "sweep/sweep_slurm.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <sstream>

#include "io/atomic_file.hpp"
#include "sweep/child_process.hpp"

namespace gpf::sweep {

namespace {

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  ::gmtime_r(&t, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

}  // namespace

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

fs::path slurm_dir(const fs::path& out) {
  return out / "slurm";
}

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

namespace {

// The points to submit: neither finished nor with a live task (two runs of one folder would
// clash). Points Slurm still runs or queues are marked queued; a point whose checkpoint cannot
// be resumed is named and counted in unreadable.
std::vector<int> points_to_submit(SweepRunner& runner, const std::map<int, TaskState>& tasks,
                                  int& unreadable) {
  std::vector<int> todo;
  unreadable = 0;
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
  return todo;
}

// One job array: the points of one block of MaxArraySize, task T running point offset + T.
struct Chunk {
  int offset;
  std::vector<int> points, tasks;
  std::string array;  // --array=...
};

std::vector<Chunk> array_chunks(const std::vector<int>& todo, int max_size, int throttle) {
  std::vector<Chunk> chunks;
  for (int p : todo) {
    const int offset = p / max_size * max_size;
    if (chunks.empty() || chunks.back().offset != offset) chunks.push_back({offset, {}, {}, {}});
    chunks.back().points.push_back(p);
    chunks.back().tasks.push_back(p - offset);
  }
  for (Chunk& c : chunks)
    c.array = id_list(c.tasks) + (throttle > 0 ? fmt::format("%{}", throttle) : "");
  return chunks;
}

// Several arrays with a throttle run one after the other, so that K tasks at a time holds for
// the sweep, not for each array.
std::vector<std::string> sbatch_args(const Chunk& c, const std::string& after,
                                     const fs::path& script) {
  std::vector<std::string> a = {"sbatch", "--parsable", "--array=" + c.array};
  if (!after.empty()) a.push_back("--dependency=afterany:" + after);
  a.insert(a.end(), {script.string(), std::to_string(c.offset)});
  return a;
}

// Submits the arrays one by one, appending each to submitted; false if sbatch failed (the
// arrays before it stay submitted).
bool submit_chunks(const SweepOptions& options, const Sweep& sweep, SweepRunner& runner,
                   const std::vector<Chunk>& chunks, std::vector<ArrayRecord>& submitted) {
  const fs::path dir = slurm_dir(runner.out()), script = dir / "array.sh";
  std::string after;
  for (const Chunk& c : chunks) {
    const std::vector<std::string> args = sbatch_args(c, after, script);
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
      return false;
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
  return true;
}

void write_jobs(const fs::path& out, const std::vector<ArrayRecord>& submitted) {
  Json arrays = Json::array();
  for (const ArrayRecord& a : submitted)
    arrays.push_back({{"job", a.job}, {"offset", a.offset}, {"points", a.points}});
  write_file_atomically(slurm_dir(out) / "jobs.json",
                        Json({{"updated", utc_now()}, {"arrays", arrays}}).dump(2) + "\n");
}

}  // namespace

int submit_slurm(const SweepOptions& options, const Sweep& sweep, SweepRunner& runner) {
  const fs::path out = runner.out(), dir = slurm_dir(out), script = dir / "array.sh";
  if (options.sbatch.find('\n') != std::string::npos) {
    print_error("--sbatch: the options must be on one line");
    return kExitUsage;
  }
  const std::vector<ArrayRecord> previous = read_arrays(out);
  bool queried = false;
  int unreadable = 0;  // points with a checkpoint that cannot be resumed: not submitted
  const std::vector<int> todo =
      points_to_submit(runner, task_states(previous, queried), unreadable);
  int queued = 0, finished = 0;
  for (const PointRun& r : runner.runs()) {
    queued += r.action == Action::queued;
    finished += r.status == Status::finished;
  }
  const std::vector<Chunk> chunks =
      array_chunks(todo, max_array_size(options.dry_run), options.throttle);
  try {
    fs::create_directories(dir);
    write_file_atomically(
        script, array_script(options, sweep, out, chunks.empty() ? "0" : chunks.front().array));
    fs::permissions(script, fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec,
                    fs::perm_options::add);
  } catch (const std::exception& e) {
    print_error(e.what());
    return kExitFailure;
  }
  if (chunks.empty()) {
    if (!options.dry_run) runner.write_index();
    fmt::print(
        "gpf: sweep {}: nothing to submit ({} of {} points finished, {} queued or running)\n",
        sweep.name, finished, runner.runs().size(), queued);
    return kExitOk;
  }
  if (options.dry_run) {
    // Only the script: index.json and jobs.json stay as they are, since nothing was submitted.
    fmt::print("gpf: sweep {}: wrote {}; not submitted (--dry-run). To submit {} point(s):\n",
               sweep.name, script.string(), todo.size());
    std::string after;
    for (const Chunk& c : chunks) {
      fmt::print("  {}\n", command_text(sbatch_args(c, after, script)));
      if (options.throttle > 0) after = "<job id of the line above>";
    }
    return kExitOk;
  }
  std::vector<ArrayRecord> submitted = previous;
  const bool submitted_all = submit_chunks(options, sweep, runner, chunks, submitted);
  try {
    if (submitted.size() > previous.size()) write_jobs(out, submitted);
    runner.write_index();
  } catch (const std::exception& e) {
    print_error(e.what());
    return kExitFailure;
  }
  if (!submitted_all) return kExitFailure;
  if (!options.quiet)
    fmt::print(
        "gpf: sweep {}: {} point(s) submitted, {} finished, {} already queued; watch with: "
        "gpf sweep {} --out {} --status\n",
        sweep.name, todo.size(), finished, queued, shell_quote(sweep.path.string()),
        shell_quote(out.string()));
  return unreadable ? kExitFailure : kExitOk;
}

}  // namespace gpf::sweep
