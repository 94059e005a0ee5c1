#pragma once
// What a finished run tells its user: summary.json (docs/file-format.md#summaryjson) and the
// lines printed at the end.
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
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
  std::vector<Observable> headline;             // scalars of the bin-wise statistics, by name
  std::vector<std::string> lower_bound_errors;  // errors with no blocking plateau (lower bounds)
  bool spacetime = false;                       // DIR/spacetime.png written
  bool movie = false;                           // DIR/movie.mp4 written
  nlohmann::ordered_json waves;                 // per band, or null without [waves]
  std::string movie_line;                       // what the movie encoder did, for the console
};

// The layout of summary.json; 1 was the layout before it had a version (one global "units"
// string, some quantities under two names). docs/file-format.md#summaryjson.
inline constexpr int kSummarySchemaVersion = 2;

// Whether the run's balances say it is steady: momentum and energy balance each within 3 of its
// errors and within 5 % of 1. steady is null without gravity (no balance to check) or without a
// value; text names what is off.
struct BalanceCheck {
  std::optional<bool> steady;
  std::string text;
};
BalanceCheck balance_check(const RunOutcome& run);

nlohmann::ordered_json summary_json(const RunOutcome& run, const std::string& version);

// The end-of-run lines on stdout (not with --quiet): rate, steady state, balances, files.
void print_report(const RunOutcome& run, const nlohmann::ordered_json& summary,
                  const std::filesystem::path& out_dir);

}  // namespace gpf
