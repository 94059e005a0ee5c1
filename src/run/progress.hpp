#pragma once
// How a run tells its progress on stderr (docs/scenes.md, "Running: gpf run"):
// - live: on a terminal (and CI unset), one self-overwriting line, redrawn about 4 times a second;
// - batch: otherwise (a batch job's log, nohup, a pipe), one whole line every output.log_every
//   wall seconds: phase, collisions per particle, rate, ETA and the balances so far;
// - off: with --quiet.
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>

namespace gpf {

class Progress {
 public:
  enum class Mode { off, live, batch };
  // The mode of a run's progress: off with --quiet, live on a terminal, batch otherwise.
  static Mode mode(bool quiet);
  // Whether a live line is wanted at all (terminal, not quiet, not CI).
  static bool wanted(bool quiet);

  explicit Progress(bool enabled) : mode_(enabled ? Mode::live : Mode::off) {}
  Progress(Mode mode, double log_every) : mode_(mode), log_every_(log_every) {}
  ~Progress() { finish(); }
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // done / target in collisions per particle within the phase; collisions is the running total
  // of collision events, for the speed. Redraws at most about 4 times per second (live), or
  // writes a line every log_every seconds (batch).
  void update(std::string_view phase, double done, double target, std::uint64_t collisions);
  // Text appended to batch lines (the balances so far); called only when a line is written.
  void set_detail(std::function<std::string()> detail) { detail_ = std::move(detail); }
  // Clears the live line so that later output starts on a clean line.
  void finish();

 private:
  using Clock = std::chrono::steady_clock;
  void batch_line(std::string_view phase, double done, double target, std::uint64_t collisions,
                  Clock::time_point now);

  Mode mode_;
  double log_every_ = 60;
  bool drawn_ = false;
  std::string phase_;
  Clock::time_point start_ = Clock::now();
  Clock::time_point phase_start_{}, last_draw_{};
  double phase_start_done_ = 0;
  std::uint64_t last_collisions_ = 0;
  double speed_ = 0;  // collisions per second, smoothed
  std::function<std::string()> detail_;
};

// "1:02:03", "2:03" or "--" when unknown.
std::string format_duration(double seconds);

}  // namespace gpf
