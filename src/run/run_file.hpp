#pragma once
// run.h5 of a finished run (docs/file-format.md): the trajectory from its spool, the time series,
// the statistics' results and the scene, written under a temporary name and renamed when whole.
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "io/trajectory_spool.hpp"
#include "scene/scene.hpp"
#include "stats/observable.hpp"
#include "stats/time_series.hpp"

namespace gpf {

class H5mdWriter;

struct RunFileContents {
  const Scene& scene;
  const std::string& command_line;
  TrajectorySpool* trajectory = nullptr;  // null without a trajectory
  std::uint64_t trajectory_frames = 0;
  const TimeSeries& series;
  std::vector<Observable> results;  // time-independent results, under /observables
  // Writes more into the open file before it is closed (the density-wave field).
  std::function<void(H5mdWriter&)> extra;
};

void write_run_file(const std::filesystem::path& path, const RunFileContents& contents);

// /h5md/author of the files gpf writes: GPF_AUTHOR, else the account's full name, else the login
// name, else "uid N" (never empty); the email from GPF_AUTHOR_EMAIL, empty if unset.
std::string run_author();
std::string run_author_email();

}  // namespace gpf
