// Fuzzing gpf run with mutated scenes: the bundled scenes/*.toml with numbers, values, keys,
// lines and bytes changed at random. Every run must end in a finished run (run.h5 and
// summary.json, exit 0) or in a clean error (exit 1 or 2, one "gpf: error: " line) - never in a
// signal, another status, or a run that does not end (docs/architecture.md#fuzzing).
//
// In CI: GPF_FUZZ_COUNT (300) scenes from GPF_FUZZ_SEED (15), GPF_FUZZ_JOBS (4) at a time, each
// bounded to a few collisions per particle, well under a minute in all. For longer runs:
//   GPF_FUZZ_COUNT=20000 GPF_FUZZ_SEED=$RANDOM build/test_fuzz
// A failing scene is kept (its path is printed) with the command that ran it.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

namespace fs = std::filesystem;

long env_number(const char* name, long fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::strtol(v, nullptr, 10) : fallback;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// Without its [sweep] section, a sweep file is a plain scene (kept now and then: the run must
// refuse it cleanly).
std::string without_sweep(const std::string& text) {
  std::string out;
  bool in_sweep = false;
  for (const std::string& line : lines_of(text)) {
    const auto first = line.find_first_not_of(" \t");
    if (first != std::string::npos && line[first] == '[')
      in_sweep = line.compare(first, 7, "[sweep]") == 0;
    if (!in_sweep) out += line + "\n";
  }
  return out;
}

class Mutator {
 public:
  explicit Mutator(std::uint64_t seed) : rng_(seed) {}

  std::string mutate(std::string text) {
    const int n = 1 + int(pick(4));
    for (int k = 0; k < n; ++k) text = once(text);
    return text;
  }

 private:
  std::size_t pick(std::size_t n) {
    return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng_);
  }
  template <class T, std::size_t N>
  const T& one_of(const T (&list)[N]) {
    return list[pick(N)];
  }

  std::string join(const std::vector<std::string>& lines) {
    std::string out;
    for (const auto& l : lines) out += l + "\n";
    return out;
  }

  std::string random_number() {
    static const char* special[] = {"0",
                                    "-1",
                                    "1",
                                    "2",
                                    "1e-300",
                                    "1e300",
                                    "-0.0",
                                    "nan",
                                    "inf",
                                    "-inf",
                                    "1e9",
                                    "2147483648",
                                    "0.5",
                                    "3",
                                    "1e-9",
                                    "7",
                                    "123456789012345678901234567890",
                                    "0x10",
                                    "1_000",
                                    "+5",
                                    "0.9069",
                                    "0.907",
                                    "1e6",
                                    "1e-6",
                                    "31",
                                    "900"};
    if (pick(3) == 0) return one_of(special);
    const double v = std::pow(10.0, double(int(pick(13)) - 6)) * (0.5 + double(pick(100)) / 50);
    std::ostringstream s;
    s << (pick(5) == 0 ? -v : v);
    return s.str();
  }

  std::string random_value() {
    static const char* values[] = {"\"x\"",
                                   "true",
                                   "false",
                                   "[1, 2]",
                                   "[]",
                                   "{a = 1}",
                                   "\"auto\"",
                                   "[0.1, 0.2]",
                                   "[[1, 2]]",
                                   "\"\"",
                                   "1979-05-27",
                                   "'lit'",
                                   "[{kind = \"Ux\"}]",
                                   "[{kind = \"pdf_ux\", bins = [1, 99]}]"};
    return pick(2) ? random_number() : one_of(values);
  }

  std::string once(const std::string& text) {
    std::vector<std::string> lines = lines_of(text);
    if (lines.empty()) lines.push_back("");
    std::string& line = lines[pick(lines.size())];
    switch (pick(10)) {
      case 0:
      case 1:
      case 2: {  // a value replaced by a number
        const auto eq = line.find('=');
        if (eq != std::string::npos) line = line.substr(0, eq + 1) + " " + random_number();
        break;
      }
      case 3: {  // a value replaced by one of another type
        const auto eq = line.find('=');
        if (eq != std::string::npos) line = line.substr(0, eq + 1) + " " + random_value();
        break;
      }
      case 4:  // a line deleted
        lines.erase(lines.begin() + long(pick(lines.size())));
        break;
      case 5:  // a line duplicated elsewhere
        lines.insert(lines.begin() + long(pick(lines.size())), line);
        break;
      case 6: {  // a key the scene may not have, in a random place (the last ones: settings
                 // whose memory scales with the scene, refused before they are allocated)
        static const char* keys[] = {"[render]\nevery = 0.5",
                                     "[movie]\nenabled = true",
                                     "[waves]\nenabled = true",
                                     "[output]\ntrajectory_every = 1",
                                     "render.spacetime = true",
                                     "[stats]\nbins = 3",
                                     "[system]\nboundary_y = \"periodic\"",
                                     "[collisions]\ntc = 0",
                                     "[run]\nwarmup = \"auto\"",
                                     "[render]\ncamera = \"wall\"\nx_range = [0, 5]",
                                     "[render]\ncolor_by = \"density\"",
                                     "[sweep]\n\"collisions.e_n\" = [0.9, 0.8]",
                                     "[a.b.c]\nd = 1",
                                     "x.y.z = 1",
                                     "[stats]\npair_resolution = 1e-6\nbins = 18",
                                     "[system]\ncell_size = 1",
                                     "[waves]\nenabled = true\ncolumn_width = 0.1",
                                     "[render]\nevery = 0.001\nspacetime_columns = 10000",
                                     "render.spacetime = true\nrender.every = 0.001"};
        lines.insert(lines.begin() + long(pick(lines.size() + 1)), one_of(keys));
        break;
      }
      case 7: {  // the text cut off
        std::string all = join(lines);
        return all.substr(0, pick(all.size() + 1));
      }
      case 8: {  // a stray character
        static const char* bytes[] = {"[",        "]",   "=",      "\"", "\\",  "#",
                                      "{",        "}",   ",",      ".",  "\t",  "\xff",
                                      "\xc3\xa9", "'''", "\"\"\"", "\r", "\x01"};
        line.insert(pick(line.size() + 1), one_of(bytes));
        break;
      }
      default: {  // a key misspelt
        const auto eq = line.find('=');
        if (eq != std::string::npos && eq > 1) line.erase(pick(eq - 1), 1);
        break;
      }
    }
    return join(lines);
  }

  std::mt19937_64 rng_;
};

struct Case {
  int index = 0;
  fs::path scene, out, err;
  std::vector<std::string> args;
  pid_t pid = -1;
  std::chrono::steady_clock::time_point started;
};

std::string command_of(const Case& c) {
  std::string s = GPF_BINARY;
  for (const auto& a : c.args) s += " '" + a + "'";
  return s;
}

TEST(Fuzz, MutatedScenesEndInAResultOrACleanError) {
  const long count = env_number("GPF_FUZZ_COUNT", 300);
  const long seed = env_number("GPF_FUZZ_SEED", 15);
  const long jobs = std::max(1L, env_number("GPF_FUZZ_JOBS", 4));
  const double timeout = double(env_number("GPF_FUZZ_TIMEOUT", 30));

  std::vector<std::string> bases;
  for (const auto& entry : fs::directory_iterator(fs::path(GPF_SOURCE_DIR) / "scenes"))
    if (entry.path().extension() == ".toml") bases.push_back(read_text(entry.path()));
  std::sort(bases.begin(), bases.end());
  ASSERT_FALSE(bases.empty());

  // In memory where there is a tmpfs: each run syncs its files (checkpoints, manifest, results),
  // which on a disk costs more than the run itself.
  std::error_code ec;
  const fs::path base = fs::is_directory("/dev/shm", ec) && ::access("/dev/shm", W_OK) == 0
                            ? fs::path("/dev/shm")
                            : fs::temp_directory_path();
  const fs::path dir = base / ("gpf-fuzz-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  Mutator mutator{std::uint64_t(seed)};
  std::mt19937_64 choose(std::uint64_t(seed) * 7919 + 1);

  std::vector<Case> running;
  int finished = 0, refused = 0, failed = 0, next = 0;
  const auto start = [&](int index) {
    const std::string& base = bases[choose() % bases.size()];
    Case c;
    c.index = index;
    c.scene = dir / ("scene-" + std::to_string(index) + ".toml");
    c.out = dir / ("out-" + std::to_string(index));
    c.err = dir / ("stderr-" + std::to_string(index) + ".txt");
    std::ofstream(c.scene, std::ios::binary)
        << mutator.mutate(choose() % 8 ? without_sweep(base) : base);
    // Bounded work, whatever the scene asks: a few collisions per particle, small frames, at
    // most ~0.2 GB of memory (about 200000 disks), checkpoints every 50 ms.
    c.args = {"run",
              c.scene.string(),
              "--out",
              c.out.string(),
              "--quiet",
              "--set",
              "run.warmup=4",
              "--set",
              "run.sample=4",
              "--set",
              "run.warmup_max=8",
              "--set",
              "output.checkpoint_every=0.05",
              "--set",
              "output.max_memory_gb=0.2",
              "--set",
              "render.width=96",
              "--set",
              "render.height=64"};
    c.pid = ::fork();
    if (c.pid == 0) {
      std::freopen("/dev/null", "w", stdout);
      std::freopen(c.err.c_str(), "w", stderr);
      ::unsetenv("CI");
      std::vector<char*> argv{const_cast<char*>(GPF_BINARY)};
      for (auto& a : c.args) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(GPF_BINARY, argv.data());
      ::_exit(127);
    }
    c.started = std::chrono::steady_clock::now();
    running.push_back(std::move(c));
  };
  const auto report = [&](const Case& c, const std::string& what) {
    ++failed;
    ADD_FAILURE() << what << "\n  scene: " << c.scene.string() << "\n  command: " << command_of(c)
                  << "\n  stderr: " << read_text(c.err) << "\n  scene text:\n"
                  << read_text(c.scene);
  };

  const auto t0 = std::chrono::steady_clock::now();
  while (next < count || !running.empty()) {
    while (next < count && long(running.size()) < jobs) start(next++);
    bool any = false;
    for (std::size_t k = 0; k < running.size(); ++k) {
      Case& c = running[k];
      int status = 0;
      const pid_t done = ::waitpid(c.pid, &status, WNOHANG);
      const double age =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - c.started).count();
      if (done != c.pid && age < timeout) continue;
      if (done != c.pid) {
        ::kill(c.pid, SIGKILL);
        ::waitpid(c.pid, &status, 0);
        report(c, "did not end within " + std::to_string(int(timeout)) + " s");
      } else if (WIFSIGNALED(status)) {
        report(c, "killed by signal " + std::to_string(WTERMSIG(status)));
      } else {
        const int code = WEXITSTATUS(status);
        const std::string err = read_text(c.err);
        const bool one_error =
            err.rfind("gpf: error: ", 0) == 0 && std::count(err.begin(), err.end(), '\n') == 1;
        if (code == 0 && fs::exists(c.out / "run.h5") && fs::exists(c.out / "summary.json")) {
          ++finished;
        } else if ((code == 1 || code == 2) && one_error) {
          ++refused;
        } else {
          report(c,
                 "exit status " + std::to_string(code) +
                     (code == 0 ? " without run.h5 and summary.json" : " without one error line"));
        }
      }
      if (failed == 0) {
        std::error_code ec;
        fs::remove_all(c.out, ec);
        fs::remove(c.scene, ec);
        fs::remove(c.err, ec);
      }
      running.erase(running.begin() + long(k));
      any = true;
      break;
    }
    if (!any) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("fuzz: %ld scenes (seed %ld) in %.1f s: %d finished, %d clean errors, %d failures\n",
              count, seed, seconds, finished, refused, failed);
  if (failed == 0) {
    std::error_code ec;
    fs::remove_all(dir, ec);
  } else {
    std::printf("fuzz: the failing scenes are kept in %s\n", dir.c_str());
  }
}

}  // namespace
