#pragma once
// gpf's exit statuses and the one form of every error it prints, "gpf: error: <what>" on
// stderr, a single line for every command (gpf sweep reads the same prefix back from a point's
// log). Here rather than with the commands because the sweep and figure libraries end in them
// too.
#include <cstdio>
#include <string_view>

namespace gpf {

// 2 for a bad command line or scene (nothing was run or written), 1 for a failure while running
// or writing, 3 for a run stopped by SIGTERM, SIGINT or SIGUSR1 after it wrote its checkpoint
// (gpf run --resume continues it; docs/cluster.md), 4 for gpf sweep --status while points are
// still running or queued in Slurm.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;
inline constexpr int kExitStopped = 3;
inline constexpr int kExitInProgress = 4;

inline constexpr std::string_view kErrorPrefix = "gpf: error: ";

inline void print_error(std::string_view message) {
  std::fwrite(kErrorPrefix.data(), 1, kErrorPrefix.size(), stderr);
  std::fwrite(message.data(), 1, message.size(), stderr);
  std::fputc('\n', stderr);
}

}  // namespace gpf
