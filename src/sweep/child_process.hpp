#pragma once
// The child processes of gpf sweep: this very gpf started into a log, a program found on PATH
// (sbatch, squeue, ...) run for its output, and command lines written as sh reads them.
#include <sys/types.h>

#include <filesystem>
#include <string>
#include <vector>

namespace gpf::sweep {

// Starts `gpf args...` (this very binary) with stdout and stderr appended to log and no stdin;
// throws std::runtime_error if it cannot start.
pid_t spawn(const std::vector<std::string>& args, const std::filesystem::path& log);

struct Captured {
  bool started = false;  // false: the program was not found or could not run
  int status = -1;       // exit status; -1 if killed (also after the timeout)
  std::string out, err;
};
// Runs a program found on PATH with no stdin and returns what it wrote; kills it after timeout
// seconds, so that an unreachable controller does not hang gpf.
Captured capture(const std::vector<std::string>& args, double timeout);

// "exit status 1", "killed by signal 9" for a status from waitpid.
std::string exit_text(int status);
// The last non-blank line of a child's log without gpf's error prefix, at most 400 characters:
// why the child failed.
std::string last_line(const std::filesystem::path& log);
// The first line of a program's output, without trailing blanks.
std::string first_line_of(const std::string& text);

// A word for sh: as it is when it is safe, else in single quotes.
std::string shell_quote(const std::string& s);
// The words quoted and joined by spaces: a command line sh runs as these arguments.
std::string command_text(const std::vector<std::string>& args);

}  // namespace gpf::sweep
