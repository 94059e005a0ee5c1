#pragma once
// One self-overwriting status line on stderr while a run goes on. Only for a person watching:
// off when stderr is not a terminal, with --quiet, or under CI (CI set in the environment).
#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>

namespace gpf {

class Progress {
 public:
  // Whether a progress line is wanted at all (terminal, not quiet, not CI).
  static bool wanted(bool quiet);

  explicit Progress(bool enabled) : enabled_(enabled) {}
  ~Progress() { finish(); }
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // done / target in collisions per particle within the phase; collisions is the running total
  // of collision events, for the speed. Redraws at most about 4 times per second.
  void update(std::string_view phase, double done, double target, std::uint64_t collisions);
  // Clears the line so that later output starts on a clean line.
  void finish();

 private:
  using Clock = std::chrono::steady_clock;
  bool enabled_;
  bool drawn_ = false;
  std::string phase_;
  Clock::time_point phase_start_{}, last_draw_{};
  double phase_start_done_ = 0;
  std::uint64_t last_collisions_ = 0;
  double speed_ = 0;  // collisions per second, smoothed
};

// "1:02:03", "2:03" or "--" when unknown.
std::string format_duration(double seconds);

}  // namespace gpf
