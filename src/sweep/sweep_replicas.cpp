#include "sweep/sweep_replicas.hpp"

#include <fmt/format.h>
#include <cstdio>

#include "common/exit_status.hpp"
#include "run/replica_combine.hpp"

namespace gpf::sweep {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

std::vector<ReplicaGroup> replica_groups(const Sweep& sweep, const fs::path& out) {
  std::vector<ReplicaGroup> groups;
  if (sweep.replicas <= 1) return groups;
  for (std::size_t i = 0; i < sweep.points.size(); ++i) {
    const SweepPoint& p = sweep.points[i];
    if (p.replica == 0) {
      ReplicaGroup g;
      g.folder = p.replica_of;
      g.dir = p.replica_of.empty() ? out : out / p.replica_of;
      groups.push_back(std::move(g));
    }
    groups.back().points.push_back(int(i));
  }
  return groups;
}

bool finished_run_folder(const fs::path& dir) {
  std::error_code ec;
  return fs::exists(dir / "run.h5", ec) && fs::exists(dir / "summary.json", ec) &&
         !fs::exists(dir / "checkpoint.gpf", ec);
}

namespace {

// A replica's folder is "<group>/seed=<s>": the group's folder and the last part of its own.
ReplicaSet replica_set(const ReplicaGroup& g, const Sweep& sweep) {
  ReplicaSet set{g.dir, {}};
  for (int i : g.points)
    set.replicas.push_back(g.dir / fs::path(sweep.points[std::size_t(i)].folder).filename());
  return set;
}

bool all_finished(const ReplicaGroup& g, const std::function<bool(int)>& finished) {
  for (int i : g.points)
    if (!finished(i)) return false;
  return true;
}

}  // namespace

bool needs_combining(const ReplicaGroup& group, const Sweep& sweep,
                     const std::function<bool(int)>& finished) {
  return all_finished(group, finished) && combined_outdated(replica_set(group, sweep));
}

int combine_finished_groups(std::vector<ReplicaGroup>& groups, const Sweep& sweep,
                            const std::function<bool(int)>& finished, bool quiet) {
  int failed = 0;
  for (ReplicaGroup& g : groups) {
    if (!all_finished(g, finished)) continue;
    const ReplicaSet set = replica_set(g, sweep);
    if (!combined_outdated(set)) continue;
    const std::string name = g.folder.empty() ? sweep.name : sweep.name + "/" + g.folder;
    try {
      combine_replicas(set, fmt::format("gpf sweep {}: {} replicas combined", sweep.path.string(),
                                        set.replicas.size()));
      g.error.clear();
      if (!quiet) {
        fmt::print("gpf: {}: combined {} replicas into {}\n", name, set.replicas.size(),
                   (g.dir / kCombinedH5).string());
        std::fflush(stdout);
      }
    } catch (const ReplicaError& e) {
      g.error = e.what();
      print_error(fmt::format("{}: cannot combine the replicas: {}", name, e.what()));
      ++failed;
    }
  }
  return failed;
}

Json replica_groups_json(const std::vector<ReplicaGroup>& groups, const Sweep& sweep,
                         const std::function<bool(int)>& finished) {
  Json list = Json::array();
  for (const ReplicaGroup& g : groups) {
    const SweepPoint& first = sweep.points[std::size_t(g.points.front())];
    Json parameters = Json::object();
    for (const auto& [key, value] : first.parameters)
      parameters[key] = std::visit([](const auto& x) { return Json(x); }, value.value);
    Json folders = Json::array(), seeds = Json::array();
    for (int i : g.points) {
      folders.push_back(sweep.points[std::size_t(i)].folder);
      seeds.push_back(sweep.points[std::size_t(i)].scene.engine.seed);
    }
    const bool done = all_finished(g, finished) && !combined_outdated(replica_set(g, sweep));
    const std::string prefix = g.folder.empty() ? "" : g.folder + "/";
    Json entry = {{"folder", g.folder.empty() ? "." : g.folder},
                  {"parameters", std::move(parameters)},
                  {"replicas", std::move(folders)},
                  {"seeds", std::move(seeds)},
                  {"state", !g.error.empty() ? "failed"
                            : done           ? "combined"
                                             : "incomplete"}};
    entry["combined"] = done
                            ? Json({{"h5", prefix + kCombinedH5}, {"json", prefix + kCombinedJson}})
                            : Json(nullptr);
    if (!g.error.empty()) entry["error"] = g.error;
    list.push_back(std::move(entry));
  }
  return list;
}

}  // namespace gpf::sweep
