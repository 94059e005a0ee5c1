#pragma once
// What a finished run tells its user: summary.json (docs/file-format.md#summaryjson) and the
// lines printed at the end.
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "engine/snapshot.hpp"
#include "run/run_clock.hpp"
#include "scene/scene.hpp"
#include "stats/observable.hpp"
#include "stats/run_summary.hpp"

namespace gpf {

// A finished run, as the report needs it.
struct RunOutcome {
  RunOutcome(const Scene& s, const RunClock& c) : scene(s), clock(c) {}
  const Scene& scene;
  const RunClock& clock;
  Counters counters;
  double collisions_per_particle = 0;
  double time = 0;
  RunSummaryResult summary;
  std::vector<Observable> headline;  // scalars of the bin-wise statistics, by name
  bool spacetime = false;            // DIR/spacetime.png written
  bool movie = false;                // DIR/movie.mp4 written
  nlohmann::ordered_json waves;      // per band, or null without [waves]
  std::string movie_line;            // what the movie encoder did, for the console
};

// The layout of summary.json; 1 was the layout before it had a version (one global "units"
// string, some quantities under two names). docs/file-format.md#summaryjson.
inline constexpr int kSummarySchemaVersion = 2;

nlohmann::ordered_json summary_json(const RunOutcome& run, const std::string& version);

// The end-of-run lines on stdout (not with --quiet): rate, steady state, balances, files.
void print_report(const RunOutcome& run, const nlohmann::ordered_json& summary,
                  const std::filesystem::path& out_dir);

}  // namespace gpf
