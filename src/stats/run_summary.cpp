#include "stats/run_summary.hpp"

#include "engine/archive.hpp"

#include <cmath>

namespace gpf {

bool RunSummary::conserves_energy(const EngineConfig& c) {
  const bool walls_elastic = c.boundary_y == BoundaryY::periodic || (c.e_w == 1 && c.beta_w == 1);
  return c.e_n == 1 && walls_elastic && c.gravity == 0;
}

void RunSummary::begin_sampling(double time) {
  sampling_ = true;
  t_begin_ = t_end_ = time;
}

void RunSummary::end_sampling(double time) {
  sampling_ = false;
  t_end_ = time;
}

void RunSummary::sample(const Snapshot& s) {
  const size_t n = s.vx.size();
  if (n == 0) return;
  double mx = 0, my = 0;
  for (size_t i = 0; i < n; ++i) mx += s.vx[i], my += s.vy[i];
  mx /= double(n);
  my /= double(n);
  double sum2 = 0;
  for (size_t i = 0; i < n; ++i) {
    const double ux = s.vx[i] - mx, uy = s.vy[i] - my;
    sum2 += ux * ux + uy * uy;
  }
  temperature_sum_ += sum2 / (2.0 * double(n));
  mean_vx_sum_ += mx;
  ++samples_;
}

RunSummaryResult RunSummary::result() const {
  RunSummaryResult r;
  r.samples = samples_;
  r.pair_collisions = pairs_;
  r.wall_collisions = walls_;
  r.tc_elastic = tc_elastic_;
  r.sampling_time = t_end_ - t_begin_;
  const double n = config_.particles;
  const double t = r.sampling_time;
  const std::uint64_t collisions = pairs_ + walls_;
  if (collisions > 0) r.tc_fraction = double(tc_elastic_) / double(collisions);
  if (samples_ > 0) {
    r.temperature = temperature_sum_ / double(samples_);
    r.mean_velocity_x = mean_vx_sum_ / double(samples_);
  }
  if (t > 0) {
    r.collision_rate = (2.0 * double(pairs_) + double(walls_)) / n / t;
    r.pair_loss_rate = pair_loss_ / t;
    r.wall_loss_rate = wall_loss_ / t;
    r.wall_momentum_rate = wall_momentum_x_ / t;
    if (config_.gravity > 0) r.wall_momentum_ratio = *r.wall_momentum_rate / (n * config_.gravity);
    if (r.temperature && *r.temperature > 0) {
      const double pa = n * *r.temperature + virial_ / (2 * t);
      r.pressure = pa / (config_.length * config_.width);
      r.pressure_Z = pa / (n * *r.temperature);
    }
    if (config_.gravity > 0 && r.mean_velocity_x && *r.mean_velocity_x > 0)
      r.energy_balance_ratio =
          (*r.pair_loss_rate + *r.wall_loss_rate) / (n * config_.gravity * *r.mean_velocity_x);
  }
  if (conserves_energy(config_) && energy_start_ && energy_end_ && *energy_start_ > 0)
    r.energy_drift = (*energy_end_ - *energy_start_) / *energy_start_;
  return r;
}

void RunSummary::save(std::ostream& out) const {
  ArchiveWriter w(out);
  w.tag("RUNSUMMA");
  visit_state(*this, [&](const auto& field) { w.put(field); });
}

void RunSummary::load(std::istream& in) {
  ArchiveReader r(in);
  r.expect("RUNSUMMA");
  visit_state(*this, [&](auto& field) { r.get(field); });
}

}  // namespace gpf
