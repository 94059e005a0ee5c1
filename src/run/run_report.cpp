#include "run/run_report.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "common/build_info.hpp"
#include "common/units.hpp"
#include "scene/schema.hpp"

namespace gpf {

using Json = nlohmann::ordered_json;

namespace {

double headline_value(const RunOutcome& run, const std::string& name) {
  for (const Observable& o : run.headline)
    if (o.path == name) return o.values[0];
  return NAN;
}

}  // namespace

BalanceCheck balance_check(const RunOutcome& run) {
  BalanceCheck check;
  if (!(run.scene.engine.gravity > 0)) return check;
  std::string off;
  for (const char* name : {"momentum_balance", "energy_balance"}) {
    const double value = headline_value(run, name);
    const double err = headline_value(run, std::string(name) + "_err");
    if (!std::isfinite(value)) return check;
    const double deviation = std::abs(value - 1);
    if (deviation > 0.05 || (std::isfinite(err) && deviation > 3 * err))
      off += fmt::format("{}{} = {:.4f} +- {:.2g}", off.empty() ? "" : ", ", name, value, err);
  }
  check.steady = off.empty();
  check.text = off.empty() ? "momentum and energy balance within 3 errors and 5 % of 1"
                           : off + ": more than 3 errors or 5 % from 1; not a steady state";
  return check;
}

// summary.json, schema version 2 (docs/file-format.md#summaryjson): one name per quantity, the
// names of run.h5 where run.h5 has the quantity (with its _err twin), and the unit of every
// number in "units", keyed by its path ("sampling.time", "waves[].phase_speed").
Json summary_json(const RunOutcome& run, const std::string& version) {
  const Scene& scene = run.scene;
  const RunClock& clock = run.clock;
  const RunSummaryResult& r = run.summary;
  const EngineConfig& e = scene.engine;
  const auto opt = [](const std::optional<double>& v) { return v ? Json(*v) : Json(nullptr); };
  const auto finite = [](double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); };
  Json units = Json::object();
  Json j;
  // Sets j[key] (or j[group][key]) and its unit.
  const auto put = [&](const std::string& key, Json value, const std::string& unit) {
    j[key] = std::move(value);
    units[key] = unit;
  };
  j["schema_version"] = kSummarySchemaVersion;
  j["name"] = scene.name;
  j["version"] = version;
  j["commit"] = std::string(gpf_commit());
  j["seed"] = e.seed;
  put("particles", e.particles, unit::dimensionless);
  put("length", e.length, unit::length);
  put("width", e.width, unit::length);
  put("area_fraction", scene.area_fraction, unit::dimensionless);
  put("collisions", run.counters.collisions(), unit::dimensionless);
  put("pair_collisions", run.counters.pair_collisions, unit::dimensionless);
  put("wall_collisions", run.counters.wall_collisions, unit::dimensionless);
  put("collisions_per_particle", run.collisions_per_particle, unit::dimensionless);
  put("time", run.time, unit::time);
  put("wall_seconds", clock.wall_seconds, unit::wall_time);
  put("collisions_per_second",
      clock.wall_seconds > 0 ? Json(double(run.counters.collisions()) / clock.wall_seconds)
                             : Json(nullptr),
      unit::per_wall_second);
  // Whole-channel values of the sampling window (src/stats/run_summary.hpp).
  put("temperature", opt(r.temperature), unit::temperature);
  j["temperature_definition"] =
      "time average of sum |v - V(t)|^2 / (2 N), V(t) the instantaneous mean velocity of all "
      "disks (bin-wise profiles are in run.h5)";
  put("pressure", opt(r.pressure), unit::stress);
  put("pair_loss_rate", opt(r.pair_loss_rate), unit::power);
  put("wall_loss_rate", opt(r.wall_loss_rate), unit::power);
  put("wall_momentum_rate", opt(r.wall_momentum_rate), unit::force);
  put("energy_drift", opt(r.energy_drift), unit::dimensionless);
  // The scalars at the top of run.h5's /observables, under their names there, with errors:
  // collision_rate, mean_tc_fraction, pressure_Z, dissipation_rate, mean_flow_rate,
  // momentum_balance, energy_balance, Kn, Kn_dilute (docs/model.md#observables).
  // The _err_lower_bound twins are flags (1 or 0 in run.h5), booleans here like every other
  // flag of summary.json.
  for (const Observable& o : run.headline) {
    const double v = o.values[0];
    if (o.path.ends_with("_err_lower_bound"))
      j[o.path] = std::isfinite(v) ? Json(v != 0) : Json(nullptr);
    else
      put(o.path, finite(v), o.unit);
  }
  j["steady_state"] = {
      {"warmup", scene.run.warmup_auto ? Json("auto") : Json(scene.run.warmup)},
      {"reached", scene.run.warmup_auto ? Json(clock.steady) : Json(nullptr)},
      {"since_time", clock.steady ? Json(clock.steady_since) : Json(nullptr)},
      {"warmup_collisions_per_particle", clock.warmup_end_cpp},
      {"note", scene.run.warmup_auto && !clock.steady
                   ? "NOT steady: warmup_max was reached before the flow rate and kinetic "
                     "energy were flat; the statistics describe a flow still developing"
                   : ""}};
  units["steady_state.warmup"] = unit::dimensionless;  // collisions per particle, or "auto"
  units["steady_state.since_time"] = unit::time;
  units["steady_state.warmup_collisions_per_particle"] = unit::dimensionless;
  const BalanceCheck balances = balance_check(run);
  j["balances_steady"] = balances.steady ? Json(*balances.steady) : Json(nullptr);
  j["balances_note"] = balances.text;
  j["errors_lower_bound"] = run.lower_bound_errors;
  j["sampling"] = {{"samples", clock.samples},
                   {"time", r.sampling_time},
                   {"sample_every", clock.sample_every},
                   {"sample_every_automatic", scene.run.sample_every == 0},
                   {"collision_rate_estimate", clock.rate_estimate},
                   {"collision_rate_estimate_method",
                    "measured over the last warm-up step (Enskog if the warm-up was empty)"},
                   {"pair_collisions", r.pair_collisions},
                   {"wall_collisions", r.wall_collisions},
                   {"tc_elastic", r.tc_elastic}};
  units["sampling.samples"] = unit::dimensionless;
  units["sampling.time"] = unit::time;
  {
    const bool asked = scene.waves.enabled && scene.waves.transits > 0;
    const char* state[] = {"not asked (waves.transits = 0)", "reached",
                           "cut by waves.transits_max_factor",
                           "no travelling wave in the whole width"};
    j["sampling"]["transits_asked"] = asked ? scene.waves.transits : 0.0;
    j["sampling"]["transits"] = asked && std::isfinite(clock.transits_measured)
                                    ? Json(clock.transits_measured)
                                    : Json(nullptr);
    j["sampling"]["transits_reached"] = clock.transits_state == transits_reached;
    j["sampling"]["transits_note"] = state[std::clamp(clock.transits_state, 0, 3)];
    units["sampling.transits_asked"] = unit::dimensionless;
    units["sampling.transits"] = unit::dimensionless;
  }
  units["sampling.sample_every"] = unit::time;
  units["sampling.collision_rate_estimate"] = unit::rate;
  units["sampling.pair_collisions"] = unit::dimensionless;
  units["sampling.wall_collisions"] = unit::dimensionless;
  units["sampling.tc_elastic"] = unit::dimensionless;
  if (!run.waves.is_null()) {
    j["waves"] = run.waves;
    units["waves[].bins"] = unit::dimensionless;
    units["waves[].S_max_over_noise"] = unit::dimensionless;
    units["waves[].wavelength"] = unit::length;
    units["waves[].coherence"] = unit::dimensionless;
    units["waves[].mean_flow_err"] = unit::velocity;
    units["waves[].phase_speed"] = unit::velocity;
    units["waves[].phase_speed_err"] = unit::velocity;
    units["waves[].mean_flow"] = unit::velocity;
    units["waves[].power_fraction"] = unit::dimensionless;
    units["waves[].kinematic_speed"] = unit::velocity;
    units["waves[].kinematic_speed_err"] = unit::velocity;
  }
  j["files"] = {{"run", "run.h5"},
                {"trajectory_frames", clock.frames},
                {"rendered_frames", clock.render_frames},
                {"spacetime", run.spacetime ? Json("spacetime.png") : Json(nullptr)},
                {"movie", run.movie ? Json("movie.mp4") : Json(nullptr)}};
  units["files.trajectory_frames"] = unit::dimensionless;
  units["files.rendered_frames"] = unit::dimensionless;
  // The unit system of these strings: run.h5's (docs/file-format.md#units).
  j["unit_system"] = {{"system", kUnitSystem},
                      {"d", unit_symbols(e.gravity > 0).d},
                      {"m", unit_symbols(e.gravity > 0).m},
                      {"tau", unit_symbols(e.gravity > 0).tau},
                      {"s", "the wall-clock second"}};
  j["units"] = std::move(units);
  j["scene"] = schema::scene_json(scene);
  return j;
}

void print_report(const RunOutcome& run, const Json& summary,
                  const std::filesystem::path& out_dir) {
  const Scene& scene = run.scene;
  const RunClock& clock = run.clock;
  fmt::print("gpf: {}: {:.6g} collisions per particle in {:.3g} s ({:.3g} collisions/s)\n",
             scene.name, run.collisions_per_particle, clock.wall_seconds,
             clock.wall_seconds > 0 ? double(run.counters.collisions()) / clock.wall_seconds : 0.0);
  if (!run.movie_line.empty()) fmt::print("gpf: {}\n", run.movie_line);
  if (scene.run.warmup_auto)
    fmt::print("gpf: {}\n", clock.steady
                                ? fmt::format("steady state from t = {:.6g}", clock.steady_since)
                                : std::string("NOT steady: warmup_max reached first"));
  const auto value = [&](const char* key) {
    return summary.contains(key) && summary[key].is_number() ? summary[key].get<double>() : NAN;
  };
  if (scene.waves.enabled && scene.waves.transits > 0)
    fmt::print("gpf: {:.3g} of {:.3g} transits of the box relative to the flow sampled ({})\n",
               clock.transits_measured, scene.waves.transits,
               summary["sampling"]["transits_note"].get<std::string>());
  if (scene.engine.gravity > 0)
    fmt::print(
        "gpf: momentum balance {:.4f} +- {:.4f}, energy balance {:.4f} +- {:.4f} (1 in "
        "steady state)\n",
        value("momentum_balance"), value("momentum_balance_err"), value("energy_balance"),
        value("energy_balance_err"));
  if (run.waves.is_array())
    for (const Json& band : run.waves) {
      const auto number = [&](const char* key) {
        return band[key].is_number() ? band[key].get<double>() : NAN;
      };
      if (!band.contains("class")) continue;  // not analysed: the note above said why
      const std::string cls = band["class"].get<std::string>();
      // A phase speed is the waves' speed only where they travel coherently.
      const std::string speed = cls == "travelling waves"
                                    ? fmt::format("phase speed {:.4g} +- {:.2g}",
                                                  number("phase_speed"), number("phase_speed_err"))
                                    : std::string("no phase speed");
      fmt::print(
          "gpf: waves in bins {}-{}: {}{} (S/S_noise up to {:.3g}, coherence {:.3f}), dominant "
          "wavelength {:.4g} d, {} against mean flow {:.4g}, kinematic {:.4g} +- {:.2g}\n",
          band["bins"][0].get<int>(), band["bins"][1].get<int>(), cls,
          band.value("slugs", false) ? " + slugs" : "", number("S_max_over_noise"),
          number("coherence"), number("wavelength"), speed, number("mean_flow"),
          number("kinematic_speed"), number("kinematic_speed_err"));
    }
  fmt::print("gpf: wrote {}\ngpf: wrote {}\n", (out_dir / "run.h5").string(),
             (out_dir / "summary.json").string());
}

}  // namespace gpf
