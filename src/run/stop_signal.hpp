#pragma once
// SIGTERM, SIGINT and SIGUSR1 ask a run to stop in order: the handler only records the signal,
// and the run loop, which looks at it after every step, writes a checkpoint and ends with
// kExitStopped (docs/cluster.md). A batch system sends one of them before it kills a job: Slurm
// SIGTERM at the time limit, or SIGUSR1 ahead of it with --signal=B:USR1@SECONDS.
namespace gpf {

// Installs the handlers (idempotent); a signal that was ignored when gpf started stays ignored.
// Without them the signals end the process as usual.
void install_stop_handlers();
// The last of those signals received since the handlers were installed, or 0.
int stop_signal();
// "SIGTERM", "SIGINT", "SIGUSR1", or "signal N".
const char* stop_signal_name(int signal);

}  // namespace gpf
