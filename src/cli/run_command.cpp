#include "cli/run_command.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <memory>
#include <stdexcept>

#include "cli/cli_error.hpp"
#include "run/progress.hpp"
#include "run/run_job.hpp"
#include "scene/scene.hpp"

namespace gpf {
namespace {

// The key of a --set argument, "collisions.e_n" for " collisions.e_n = 0.9".
std::string set_key(const std::string& argument) {
  std::string key = argument.substr(0, argument.find('='));
  key.erase(std::remove_if(key.begin(), key.end(), [](unsigned char c) { return std::isspace(c); }),
            key.end());
  return key;
}

}  // namespace

int run_command(const RunOptions& options) {
  std::unique_ptr<RunJob> job;
  if (!options.resume.empty()) {
    try {
      job = RunJob::resume(options.resume, options.gl);
    } catch (const std::exception& e) {
      print_error(e.what());
      return kExitFailure;
    }
  } else {
    Scene scene;
    try {
      std::vector<std::string> overrides = options.overrides;
      if (!options.gl.empty()) overrides.push_back("render.gl=" + options.gl);
      scene = load_scene(options.scene, overrides);
    } catch (const SceneError& e) {
      print_error(e.what());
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
      print_error(fmt::format(
          "{}: is a sweep (its [sweep] lists {}); run it with gpf sweep, or run one point with "
          "--set for each of {}",
          scene.path.string(), keys, keys));
      return kExitUsage;
    }
    // Created before the run, so that an unwritable place fails now rather than after hours.
    const std::filesystem::path out_dir =
        options.out.empty() ? std::filesystem::path("renders") / scene.name : options.out;
    try {
      std::filesystem::create_directories(out_dir);
    } catch (const std::filesystem::filesystem_error& e) {
      print_error(fmt::format("cannot create the output directory {}: {}", out_dir.string(),
                              e.code().message()));
      return kExitFailure;
    }
    try {
      job = std::make_unique<RunJob>(scene, out_dir, options.command_line);
    } catch (const std::invalid_argument& e) {
      // The scene passed its own checks, so this is a rule only the engine knows.
      print_error(
          fmt::format("{}: the engine rejects this scene: {}", scene.path.string(), e.what()));
      return kExitUsage;
    } catch (const std::exception& e) {  // e.g. out of memory for a huge N
      print_error(
          fmt::format("{}: cannot set up the simulation: {}", scene.path.string(), e.what()));
      return kExitFailure;
    }
  }
  try {
    Progress progress(Progress::wanted(options.quiet));
    job->run(progress, options.quiet);
  } catch (const std::exception& e) {
    print_error(e.what());
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace gpf
