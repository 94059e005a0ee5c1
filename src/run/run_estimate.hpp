#pragma once
// What a run will write and how much memory it needs, estimated from its scene before anything
// is allocated, and the bounds on both (output.max_disk_gb, output.max_memory_gb): a scene whose
// estimate exceeds them is refused with the estimate in the message, instead of filling the
// disk (trajectory_every = 1e-300) or the memory (N = 2e8) after hours
// (docs/scenes.md#bounds-on-output-and-memory).
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "scene/scene.hpp"

namespace gpf {

// The run cannot fit in the bounds (nothing was run or written); the message has the estimate.
class RunRefused : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RunEstimate {
  double time = 0;  // simulated time still to run
  double rate = 0;  // collisions per particle per unit time it was estimated with
  double trajectory_frames = 0, trajectory_bytes = 0;  // bytes: the spool and run.h5's copy
  double render_frames = 0, frame_bytes = 0;           // PNG files and movie
  double waves_bytes = 0;
  double memory_bytes = 0;
  // Parts of memory_bytes that scale with the scene's settings rather than with the disks.
  double cell_bytes = 0, stats_bytes = 0, spacetime_bytes = 0;
  double waves_columns = 0;  // columns of the density-wave field (0 without [waves])
  double disk_bytes() const { return trajectory_bytes + frame_bytes + waves_bytes; }
  // "trajectory 1e+303 frames of 28.8 kB = 2.9e+298 GB, ..." (the parts that are not 0).
  std::string disk_text() const;
};

// The bounds of a run into out: the scene's, or the free space of out's file system and 80 % of
// the memory (of the cgroup's limit, if lower).
struct RunLimits {
  double disk_bytes = 0, memory_bytes = 0;
  std::string disk_text, memory_text;  // "output.max_disk_gb = auto (the 69 GB free in DIR)"
};
RunLimits run_limits(const Scene& scene, const std::filesystem::path& out);

// Bytes of one trajectory frame of n disks in the spool and in run.h5 (step, time, x, y, vx, vy,
// and the int32 image counts along x and y).
double trajectory_frame_bytes(double n);
// Bytes of one PNG frame (and its movie frame) of the scene's size, as a bound.
double rendered_frame_bytes(const Scene& scene);

// Estimates the run from the start (collisions per particle from the scene's run lengths, the
// rate from the Enskog collision frequency at the scene's temperature, or a gravity-driven
// channel's), or, with rate > 0, the cpp_left collisions per particle still to do at that rate.
RunEstimate estimate_run(const Scene& scene, double rate = 0, double cpp_left = 0);

// Throws RunRefused naming the scene, the estimate and the bound if the estimate exceeds it.
void check_run_fits(const Scene& scene, const RunEstimate& estimate, const RunLimits& limits,
                    bool memory = true);

}  // namespace gpf
