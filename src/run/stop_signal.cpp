#include "run/stop_signal.hpp"

#include <signal.h>

#include <atomic>
#include <cstdio>

namespace gpf {
namespace {

// Lock-free, so that the handler may store it (async-signal-safe).
std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free);

extern "C" void record_signal(int signal) {
  g_signal.store(signal, std::memory_order_relaxed);
}

}  // namespace

void install_stop_handlers() {
  struct sigaction action {};
  action.sa_handler = record_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;  // reads and writes in progress go on; the loop sees the flag
  // SIGHUP: a closed ssh session or a batch system's stop; each ends the run with a checkpoint.
  for (int signal : {SIGTERM, SIGINT, SIGUSR1, SIGHUP}) {
    // A signal ignored on entry stays ignored: a shell's `cmd &` ignores SIGINT, and so does
    // whoever asked for it with `trap '' INT`.
    struct sigaction old {};
    if (sigaction(signal, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;
    sigaction(signal, &action, nullptr);
  }
  // `gpf run ... | head`: a reader that went away makes writes fail with EPIPE (reported as an
  // error) instead of killing the run before its results are written.
  ::signal(SIGPIPE, SIG_IGN);
}

int stop_signal() {
  return g_signal.load(std::memory_order_relaxed);
}

const char* stop_signal_name(int signal) {
  switch (signal) {
    case SIGTERM:
      return "SIGTERM";
    case SIGINT:
      return "SIGINT";
    case SIGUSR1:
      return "SIGUSR1";
    case SIGHUP:
      return "SIGHUP";
  }
  static thread_local char text[32];
  std::snprintf(text, sizeof text, "signal %d", signal);
  return text;
}

}  // namespace gpf
