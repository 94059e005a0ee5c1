#include "cli/run_command.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli/cli_error.hpp"
#include "io/run_folder.hpp"
#include "run/progress.hpp"
#include "run/run_estimate.hpp"
#include "run/run_job.hpp"
#include "scene/scene.hpp"

namespace gpf {
namespace {

std::string g_last_error;

// Prints the error as every command does, and keeps it for last_run_error().
void report_error(const std::string& message) {
  g_last_error = message;
  print_error(message);
}

// The key of a --set argument, "collisions.e_n" for " collisions.e_n = 0.9".
std::string set_key(const std::string& argument) {
  std::string key = argument.substr(0, argument.find('='));
  key.erase(std::remove_if(key.begin(), key.end(), [](unsigned char c) { return std::isspace(c); }),
            key.end());
  return key;
}

// A folder that cannot be used: another run holds it (1, try later), or what it holds is in the
// way of what was asked (2: nothing was run or written; another --out or --force would do).
int folder_status(const RunFolderError& e) {
  return e.kind() == RunFolderError::Kind::refused ? kExitUsage : kExitFailure;
}

// What a resumed run would silently ignore: it continues the scene and the folder it started
// with, so only --gl and --quiet apply to it.
std::string ignored_by_resume(const RunOptions& o) {
  std::string given;
  const auto add = [&](const std::string& what) { given += (given.empty() ? "" : ", ") + what; };
  if (!o.out.empty())
    add(fmt::format("--out {} (it writes into {} itself)", o.out.string(), o.resume.string()));
  if (!o.overrides.empty()) add("--set (it keeps the scene it was started with)");
  if (o.force) add("--force (it replaces nothing)");
  return given;
}

// The scenes installed with gpf (cmake --install): PREFIX/share/gpf/scenes, found from
// PREFIX/bin/gpf's own path; empty for a gpf that runs from its build folder.
std::filesystem::path installed_scene_dir() {
#ifdef GPF_INSTALLED_SCENE_DIR
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  const auto dir = (exe.parent_path() / GPF_INSTALLED_SCENE_DIR).lexically_normal();
  if (std::filesystem::is_directory(dir, ec)) return dir;
#endif
  return {};
}

// The scene file to load: the path as given, or, for a bare name (no folder) that is not in the
// working folder, the installed scene of that name (with or without .toml), so that
// `gpf run quickstart.toml` works from anywhere with an installed gpf. A scene found nowhere is
// a SceneError that names the installed scenes' folder.
std::filesystem::path find_scene(const std::filesystem::path& scene) {
  std::error_code ec;
  if (std::filesystem::exists(scene, ec) || scene.has_parent_path()) return scene;
  const std::filesystem::path dir = installed_scene_dir();
  if (dir.empty()) return scene;
  for (const auto& name : {scene, std::filesystem::path(scene.string() + ".toml")})
    if (std::filesystem::is_regular_file(dir / name, ec)) return dir / name;
  throw SceneError(fmt::format(
      "{}: scene file not found, neither here nor among the installed scenes in {} (give a "
      "path, or one of the names there, e.g. quickstart.toml)",
      scene.string(), dir.string()));
}

}  // namespace

const std::string& last_run_error() {
  return g_last_error;
}

int run_command(const RunOptions& options) {
  std::unique_ptr<RunJob> job;
  if (!options.resume.empty()) {
    if (const std::string ignored = ignored_by_resume(options); !ignored.empty()) {
      report_error(fmt::format(
          "--resume continues a run exactly as it was started and would ignore {}; only --gl and "
          "--quiet apply to a resumed run (to change the scene, start a new run with --force)",
          ignored));
      return kExitUsage;
    }
    try {
      job = RunJob::resume(options.resume, options.gl);
    } catch (const std::exception& e) {
      report_error(e.what());
      return kExitFailure;
    }
  } else {
    Scene scene;
    try {
      std::vector<std::string> overrides = options.overrides;
      if (!options.gl.empty()) overrides.push_back("render.gl=" + options.gl);
      scene = load_scene(find_scene(options.scene), overrides);
    } catch (const SceneError& e) {
      report_error(e.what());
      return kExitUsage;
    }
    // A sweep file runs as one of its points only when every swept key is given: running the
    // base scene with the lists silently ignored would not be what the file asks for.
    std::vector<std::string> missing;
    for (const auto& key : scene.swept_keys) {
      const bool given = std::any_of(options.overrides.begin(), options.overrides.end(),
                                     [&](const std::string& o) { return set_key(o) == key; });
      if (!given) missing.push_back(key);
    }
    if (!missing.empty()) {
      std::string keys;
      for (const auto& k : missing) keys += (keys.empty() ? "" : ", ") + k;
      report_error(fmt::format(
          "{}: is a sweep (its [sweep] lists {}); run it with gpf sweep, or run one point with "
          "--set for each of {}",
          scene.path.string(), keys, keys));
      return kExitUsage;
    }
    // Running only the first replica would quietly give one seed where the scene asks for R.
    if (scene.run.replicas > 1) {
      report_error(fmt::format(
          "{}: run.replicas = {} asks for {} runs with the seeds {} to {}; run them with gpf "
          "sweep {} (each into seed=<s>/, combined into combined.h5), or one of them with --set "
          "run.replicas=1",
          scene.path.string(), scene.run.replicas, scene.run.replicas, scene.engine.seed,
          scene.engine.seed + std::uint64_t(scene.run.replicas - 1), scene.path.string()));
      return kExitUsage;
    }
    // Created before the run, so that an unwritable place fails now rather than after hours.
    const std::filesystem::path out_dir =
        options.out.empty() ? std::filesystem::path("renders") / scene.name : options.out;
    // The folders made here: a run refused or failing to start leaves none of them behind.
    std::vector<std::filesystem::path> made;
    for (std::filesystem::path p = out_dir; !p.empty() && !std::filesystem::exists(p);
         p = p.parent_path())
      made.push_back(p);
    const auto unmake = [&] {
      std::error_code ec;
      for (const auto& p : made) std::filesystem::remove(p, ec);  // only if empty
    };
    try {
      std::filesystem::create_directories(out_dir);
    } catch (const std::filesystem::filesystem_error& e) {
      unmake();
      report_error(fmt::format("cannot create the output directory {}: {}", out_dir.string(),
                               e.code().message()));
      return kExitFailure;
    }
    const auto refuse = [&](const std::string& message, int status) {
      job.reset();  // releases the folder's lock, and removes the lock file
      unmake();
      report_error(message);
      return status;
    };
    try {
      job = std::make_unique<RunJob>(scene, out_dir, options.command_line, options.force);
    } catch (const RunFolderError& e) {
      return refuse(e.what(), folder_status(e));
    } catch (const RunRefused& e) {  // more output or memory than the bounds allow
      return refuse(e.what(), kExitUsage);
    } catch (const std::invalid_argument& e) {
      // The scene passed its own checks, so this is a rule only the engine knows.
      return refuse(
          fmt::format("{}: the engine rejects this scene: {}", scene.path.string(), e.what()),
          kExitUsage);
    } catch (const std::exception& e) {  // e.g. out of memory for a huge N
      return refuse(
          fmt::format("{}: cannot set up the simulation: {}", scene.path.string(), e.what()),
          kExitFailure);
    }
  }
  try {
    const double log_every = job->scene().output.log_every;
    Progress::Mode mode = Progress::mode(options.quiet);
    if (mode == Progress::Mode::batch && !(log_every > 0)) mode = Progress::Mode::off;
    Progress progress(mode, log_every);
    try {
      job->run(progress, options.quiet);
    } catch (const RunStopped& e) {
      progress.finish();
      fmt::print(stderr, "gpf: {}\n", e.what());
      return kExitStopped;
    }
  } catch (const std::exception& e) {
    report_error(e.what());
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace gpf
