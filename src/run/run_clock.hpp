#pragma once
// Everything about a run's progress that is not inside the engine or the accumulators: plain
// values, stored verbatim in checkpoints.
#include <cstdint>

namespace gpf {

struct RunClock {
  int phase = 0;               // 0 warm-up, 1 sampling, 2 finished
  double warmup_chunk_dt = 0;  // time per warm-up step (re-estimated each step)
  double sample_every = 0;     // time between samples
  double rate_estimate = 0;    // collisions per particle per unit time (for sample_every)
  double warmup_end_cpp = 0;   // collisions per particle when sampling began
  double warmup_end_time = 0;
  bool steady = false;      // with warm-up "auto": steady state reached
  double steady_since = 0;  // time from which the flow was steady
  double sampling_origin_cpp = 0;
  std::uint64_t sampling_origin_units = 0;  // Simulation::collision_units_done() then
  // The warm-up step under way (a checkpoint may fall inside one): where it began and ends.
  bool warmup_step_open = false;
  double warmup_step_t0 = 0, warmup_step_c0 = 0, warmup_step_end = 0;
  double sampling_begin = 0;  // time of sampling start
  std::uint64_t samples = 0;  // samples taken
  std::uint64_t frames = 0;   // trajectory frames written
  std::uint64_t trajectory_bytes = 0;
  std::uint64_t trajectory_hash = 0x6770667472616a31ULL;  // TrajectorySpool::kHashSeed
  std::uint64_t series_points = 0;
  double wall_seconds = 0;  // accumulated over all sessions of this run
  // [render]: frames drawn so far (frame k is at time k * render.every), and the colour range
  // the first one fixed, so that a resumed run numbers and colours its frames the same.
  std::uint64_t render_frames = 0;
  bool render_range_fixed = false;
  double render_lo = 0, render_hi = 0;
  // [waves]: the field's clock (sample k at waves_origin + k waves_every) and frame, fixed when
  // sampling begins.
  double waves_every = 0;
  bool waves_automatic = false;
  double waves_frame_velocity = 0, waves_origin = 0;
  std::uint64_t waves_samples = 0;
  // [waves] transits: what the sampling measured of the pattern's own clock when it ended.
  int transits_state = 0;        // TransitsState
  double transits_measured = 0;  // sampling time |c - U| / L
  double transits_speed = 0;     // |c - U| it was measured with (sqrt(g d))
};

// Whether a run's sampling covered [waves] transits.
enum TransitsState : int {
  transits_not_asked = 0,
  transits_reached = 1,
  transits_cut = 2,      // the bound transits_max_factor came first
  transits_no_wave = 3,  // the whole width has no travelling wave: nothing to count
};

}  // namespace gpf
