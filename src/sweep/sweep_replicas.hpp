#pragma once
// The replica groups of a sweep with run.replicas > 1: which points replicate which, their
// combination into <point>/combined.h5 and combined.json once all are finished, and their entry
// in index.json (docs/scenes.md, "Replicas").
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "scene/scene.hpp"

namespace gpf::sweep {

struct ReplicaGroup {
  std::string folder;         // the point's folder, "" for a plain scene
  std::filesystem::path dir;  // where combined.h5 goes
  std::vector<int> points;    // indices into Sweep::points, in seed order
  std::string error;          // why the last combination failed
};

// The groups of the sweep, in point order; empty without replicas.
std::vector<ReplicaGroup> replica_groups(const Sweep& sweep, const std::filesystem::path& out);

// A point folder that holds a finished run (run.h5 and summary.json, no checkpoint).
bool finished_run_folder(const std::filesystem::path& dir);

// Combines every group whose points are all finished (by finished(point index)) and whose
// combined files are missing or older than a replica's run.h5; a line per group combined unless
// quiet, one error line per group that cannot be. Returns the number of groups that failed.
int combine_finished_groups(std::vector<ReplicaGroup>& groups, const Sweep& sweep,
                            const std::function<bool(int)>& finished, bool quiet);

// A group whose replicas are all finished but whose combined files are missing or older than a
// replica's run.h5.
bool needs_combining(const ReplicaGroup& group, const Sweep& sweep,
                     const std::function<bool(int)>& finished);

// index.json's "replica_groups": folder, parameters, replicas and seeds, state ("combined",
// "incomplete" or "failed"), the combined files.
nlohmann::ordered_json replica_groups_json(const std::vector<ReplicaGroup>& groups,
                                           const Sweep& sweep,
                                           const std::function<bool(int)>& finished);

}  // namespace gpf::sweep
