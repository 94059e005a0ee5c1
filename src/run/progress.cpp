#include "run/progress.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace gpf {

bool Progress::wanted(bool quiet) {
  return !quiet && ::isatty(STDERR_FILENO) && std::getenv("CI") == nullptr;
}

Progress::Mode Progress::mode(bool quiet) {
  if (quiet) return Mode::off;
  return wanted(false) ? Mode::live : Mode::batch;
}

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--";
  const auto s = static_cast<long long>(std::llround(seconds));
  if (s >= 3600) return fmt::format("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60);
  return fmt::format("{}:{:02}", s / 60, s % 60);
}

void Progress::update(std::string_view phase, double done, double target,
                      std::uint64_t collisions) {
  if (mode_ == Mode::off) return;
  const auto now = Clock::now();
  if (mode_ == Mode::batch) {
    batch_line(phase, done, target, collisions, now);
    return;
  }
  if (phase != phase_) {
    phase_ = phase;
    phase_start_ = now;
    phase_start_done_ = done;
    if (last_draw_ == Clock::time_point{}) last_draw_ = now, last_collisions_ = collisions;
  } else if (now - last_draw_ < std::chrono::milliseconds(250)) {
    return;
  }
  const double since_draw = std::chrono::duration<double>(now - last_draw_).count();
  if (since_draw > 0 && collisions >= last_collisions_) {
    const double instant = double(collisions - last_collisions_) / since_draw;
    speed_ = speed_ > 0 ? 0.7 * speed_ + 0.3 * instant : instant;  // steadier digits
  }
  last_draw_ = now;
  last_collisions_ = collisions;
  const double elapsed = std::chrono::duration<double>(now - phase_start_).count();
  const double rate = elapsed > 0 ? (done - phase_start_done_) / elapsed : 0;
  const double eta = rate > 0 ? std::max(0.0, target - done) / rate : NAN;
  const int decimals = target >= 100 ? 0 : 1;  // whole collisions per particle are enough
  const std::string speed = speed_ > 0 ? fmt::format("{:.3g}", speed_) : "--";
  fmt::print(stderr, "\r\033[Kgpf: {:<6} {:.{}f} / {:.{}f} collisions/particle  {} coll/s  ETA {}",
             phase, done, decimals, target, decimals, speed, format_duration(eta));
  std::fflush(stderr);
  drawn_ = true;
}

// One whole line per log_every seconds of this session, the first one log_every seconds after
// the start (a short run writes none): nothing a log reader has to undo.
void Progress::batch_line(std::string_view phase, double done, double target,
                          std::uint64_t collisions, Clock::time_point now) {
  if (phase != phase_) {
    phase_ = phase;
    phase_start_ = now;
    phase_start_done_ = done;
  }
  if (last_draw_ == Clock::time_point{}) last_draw_ = start_, last_collisions_ = collisions;
  const double since_line = std::chrono::duration<double>(now - last_draw_).count();
  if (!(since_line >= log_every_)) return;
  const double speed =
      collisions >= last_collisions_ ? double(collisions - last_collisions_) / since_line : 0;
  last_draw_ = now;
  last_collisions_ = collisions;
  const double elapsed = std::chrono::duration<double>(now - phase_start_).count();
  const double rate = elapsed > 0 ? (done - phase_start_done_) / elapsed : 0;
  const double eta = rate > 0 ? std::max(0.0, target - done) / rate : NAN;
  const int decimals = target >= 100 ? 0 : 1;
  const std::string detail = detail_ ? detail_() : std::string();
  fmt::print(stderr,
             "gpf: {} {}: {:.{}f} / {:.{}f} collisions/particle ({:.0f}%), {:.3g} collisions/s, "
             "ETA {}{}{}\n",
             format_duration(std::chrono::duration<double>(now - start_).count()), phase, done,
             decimals, target, decimals, target > 0 ? 100 * done / target : 100.0, speed,
             format_duration(eta), detail.empty() ? "" : ", ", detail);
  std::fflush(stderr);
}

void Progress::finish() {
  if (!drawn_) return;
  fmt::print(stderr, "\r\033[K");
  std::fflush(stderr);
  drawn_ = false;
}

}  // namespace gpf
