#pragma once
// The local runner of gpf sweep: every point surveyed before anything runs (finished, to be
// resumed, to be started, or a folder of another scene), the unfinished ones run as child
// `gpf run` processes, several at a time, and DIR/index.json kept up to date. Slurm, --status
// and --point use its survey and its index.json too.
#include <cstddef>
#include <string>
#include <vector>

#include "sweep/sweep.hpp"
#include "sweep/sweep_points.hpp"
#include "sweep/sweep_replicas.hpp"

namespace gpf::sweep {

// One self-overwriting line on stderr with the sweep's totals, only for a person watching; it
// is cleared before every point line so that lines never interleave.
class StatusLine {
 public:
  explicit StatusLine(bool enabled) : enabled_(enabled) {}
  ~StatusLine() { clear(); }
  void draw(const std::string& text);
  void clear();

 private:
  bool enabled_;
  bool drawn_ = false;
};

class SweepRunner {
 public:
  SweepRunner(const SweepOptions& options, const Sweep& sweep, fs::path out);

  std::vector<PointRun>& runs() { return runs_; }
  std::vector<ReplicaGroup>& groups() { return groups_; }
  bool finished(int index) const { return runs_[std::size_t(index)].status == Status::finished; }
  const fs::path& out() const { return out_; }

  // Decides for every point whether it is done, to be resumed or to be started, before anything
  // runs. Returns the folders that hold another scene's results (then nothing may run).
  std::vector<std::string> survey();
  void survey(PointRun& r, std::vector<std::string>& conflicts);

  // Runs the points that are not finished; the exit status of the sweep.
  int run();

  // Reads the key values of a finished point; false if its summary.json is unusable.
  bool read_values(PointRun& r);

  void write_index() const;

  // The arguments of `gpf run` for the point: resume its checkpoint, or start it.
  std::vector<std::string> run_arguments(const PointRun& r) const;

 private:
  bool launch(PointRun& r);
  void fail(PointRun& r, const std::string& error);
  void complete(PointRun& r, int status, int stop);
  void report(const PointRun& r);
  std::string overall(Clock::time_point start, int running) const;

  const SweepOptions& options_;
  const Sweep& sweep_;
  fs::path out_;
  StatusLine line_;
  std::vector<PointRun> runs_;
  std::vector<ReplicaGroup> groups_;
  std::size_t reported_ = 0;
};

}  // namespace gpf::sweep
