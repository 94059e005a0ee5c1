#include "run/stall_watch.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "engine/simulation.hpp"
#include "scene/schema.hpp"

namespace gpf {

StallWatch::StallWatch(const Scene& scene, double rate) : scene_(scene), rate_(rate) {}

void StallWatch::mark(Simulation& sim) {
  // How far the engine has got, as look() measures it: time() stays where the caller last
  // stopped while budgets of events go on beyond it.
  const double next = sim.next_event_time();
  last_time_ = window_time_ = std::isfinite(next) ? std::max(sim.time(), next) : sim.time();
  last_cpp_ = window_cpp_ = sim.collisions_per_particle();
  marked_ = true;
}

// What stops inelastic collapse, for the message: the TC model, or more of it.
std::string StallWatch::remedy() const {
  const EngineConfig& e = scene_.engine;
  if (e.tc > 0)
    return fmt::format(
        "collisions.tc = {} does not stop it here: try a larger tc (the TC model "
        "makes a collision elastic if a partner collided less than tc ago), or a "
        "larger e_n",
        schema::format_number(e.tc));
  return "nothing stops it with collisions.tc = 0: switch on the TC model (collisions.tc, e.g. "
         "tc = 1e-5, makes a collision elastic if a partner collided less than tc ago), or use a "
         "larger e_n";
}

std::string StallWatch::restitution() const {
  const EngineConfig& e = scene_.engine;
  return fmt::format("collisions.e_n = {}, e_w = {}", schema::format_number(e.e_n),
                     schema::format_number(e.e_w));
}

void StallWatch::collapse(double rate, double time) const {
  throw StallError(fmt::format(
      "{}: the run stalls in inelastic collapse at t = {:.6g}: {:.3g} collisions per particle "
      "per unit time, {:.2g} times what this scene should see ({:.3g}), while simulated time "
      "hardly advances ({}); {}",
      scene_.path.string(), time, rate, rate / rate_, rate_, restitution(), remedy()));
}

void StallWatch::look(Simulation& sim) {
  if (!marked_) return mark(sim);
  if (!(rate_ > 0 && std::isfinite(rate_))) return;
  // How far the engine has got: every event before its next one is done.
  const double next = sim.next_event_time();
  const double reached = std::isfinite(next) ? std::max(sim.time(), next) : sim.time();
  const double cpp = sim.collisions_per_particle();
  const double dt = reached - last_time_, dcpp = cpp - last_cpp_;
  if (dcpp > 0 && !(dt > 0) && std::isfinite(reached))
    throw StallError(fmt::format(
        "{}: the run stalls{}: simulated time has stopped at t = {:.17g}, {:.3g} collisions per "
        "particle without it advancing by one bit ({}); {}",
        scene_.path.string(),
        scene_.engine.e_n < 1 || scene_.engine.e_w < 1 ? " in inelastic collapse" : "", reached,
        dcpp, restitution(), remedy()));
  if (dcpp >= 1 && dt > 0 && dcpp / dt > kDivergence * rate_) collapse(dcpp / dt, reached);
  last_time_ = std::max(last_time_, reached);
  last_cpp_ = cpp;
  const double window = last_time_ - window_time_;
  if (window * rate_ >= kWindow) {
    const double got = cpp - window_cpp_;
    if (got < kStopped * window * rate_)
      throw StallError(fmt::format(
          "{}: the run stalls: collisions have all but stopped ({:.3g} "
          "collisions per particle from t = {:.6g} to {:.6g}, where this scene should see about "
          "{:.3g}): the disks no longer collide (their motion across the channel died out, or "
          "the gas cooled down: too few disks, or dissipation without gravity to drive them), so "
          "its collision target cannot be reached",
          scene_.path.string(), got, window_time_, last_time_, window * rate_));
    window_time_ = last_time_;
    window_cpp_ = cpp;
  }
}

}  // namespace gpf
