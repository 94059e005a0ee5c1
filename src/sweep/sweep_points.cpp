#include "sweep/sweep_points.hpp"

#include <fmt/format.h>

#include <variant>

#include "run/progress.hpp"

namespace gpf::sweep {

const char* status_name(Status s) {
  switch (s) {
    case Status::pending:
      return "pending";
    case Status::running:
      return "running";
    case Status::finished:
      return "finished";
    case Status::failed:
      return "failed";
  }
  return "?";
}

const char* action_name(Action a) {
  switch (a) {
    case Action::none:
      return "none";
    case Action::skipped:
      return "skipped";
    case Action::started:
      return "started";
    case Action::resumed:
      return "resumed";
    case Action::submitted:
      return "submitted";
    case Action::queued:
      return "queued";
  }
  return "?";
}

std::string duration_text(double seconds) {
  return seconds < 60 ? fmt::format("{:.2g} s", seconds) : format_duration(seconds);
}

Json parameter_json(const SweepValue& v) {
  return std::visit([](const auto& x) { return Json(x); }, v.value);
}

std::string first_difference(const Json& want, const Json& have, const std::string& prefix) {
  if (want.is_object() && have.is_object()) {
    for (const auto& [k, v] : want.items()) {
      const std::string key = prefix.empty() ? k : prefix + "." + k;
      if (!have.contains(k)) return key + " is missing from the stored run";
      const std::string d = first_difference(v, have[k], key);
      if (!d.empty()) return d;
    }
    return "";
  }
  if (want == have) return "";
  return fmt::format("{} = {} in this sweep, {} in the stored run", prefix, want.dump(),
                     have.dump());
}

}  // namespace gpf::sweep
