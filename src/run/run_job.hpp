#pragma once
// The run protocol: one run of a scene from the first collision to run.h5 and summary.json.
// Warm-up (fixed or until the flow is steady), sampling at fixed time intervals, trajectory and
// rendered frames on their own clocks, the density-wave field on its own clock, and checkpoints
// from which a killed run resumes bit for bit (docs/scenes.md#running-gpf-run).
#include <filesystem>
#include <memory>
#include <string>

#include "run/run_clock.hpp"
#include "scene/scene.hpp"

namespace gpf {

class Progress;
class Simulation;

class RunJob {
 public:
  // A new run of the scene into out_dir (which must exist).
  RunJob(const Scene& scene, std::filesystem::path out_dir, std::string command_line);
  // Resumes the run whose checkpoint is in out_dir; throws std::runtime_error if there is none
  // or it is unreadable. A non-empty gl replaces the stored scene's render.gl (gpf run --gl).
  static std::unique_ptr<RunJob> resume(const std::filesystem::path& out_dir,
                                        const std::string& gl = {});
  // The scene of the run checkpointed in out_dir, without loading its state (cheap); throws
  // std::runtime_error like resume().
  static Scene checkpoint_scene(const std::filesystem::path& out_dir);
  ~RunJob();

  // The phases, in order; run() does what is left of them.
  void warm_up(Progress& progress);  // until sampling may begin
  void sample(Progress& progress);   // until the sampling target
  void finish(bool quiet);           // run.h5, summary.json, pictures; removes the checkpoint
  void run(Progress& progress, bool quiet);

  // Writes the checkpoint now (it is also written every output.checkpoint_every seconds).
  void save_checkpoint();

  const Scene& scene() const;
  const RunClock& clock() const;
  const Simulation& simulation() const;

 private:
  struct State;
  explicit RunJob(std::unique_ptr<State> state);
  std::unique_ptr<State> s_;
};

}  // namespace gpf
