#pragma once
// Whole-system observables of one run, for summary.json: time averages over fixed-interval
// samples plus sums over the collisions of the sampling phase.
//
// Definitions (engine units, m = d = 1):
// - temperature: per degree of freedom, sum_i |v_i - V(t)|^2 / (2 N), V(t) the instantaneous
//   mean velocity of all disks, averaged over the samples. In a channel this includes the
//   spread of the mean flow profile U_x(y) across the width, so it is larger than the bin-wise
//   granular temperature; in a homogeneous periodic box the two agree.
// - pressure_Z = P A / (N T), P A = N T + (1 / (2 t_s)) sum_pairs r_ij . dp_i (2D virial; pair
//   collisions only, so with walls it is the bulk part, not the wall normal stress).
// - collision_rate: collisions per particle per unit time, (2 pair + wall) / N / t_s, as the
//   engine counts collisions per particle.
// - wall_momentum_ratio: x-momentum taken by the walls per unit time, sum(-dpx) / t_s, over the
//   momentum gravity feeds in, N m g; 1 in steady state.
// - energy_balance_ratio: pair + wall dissipation rate over the power of gravity N g <c_x>.
// - energy_drift: (E_end - E_start) / E_start over the whole run, for conservative runs only.
#include <cstdint>
#include <istream>
#include <optional>
#include <ostream>

#include "engine/config.hpp"
#include "engine/snapshot.hpp"

namespace gpf {

struct RunSummaryResult {
  std::uint64_t samples = 0;
  std::uint64_t pair_collisions = 0;  // during sampling
  std::uint64_t wall_collisions = 0;
  std::uint64_t tc_elastic = 0;
  double sampling_time = 0;
  std::optional<double> temperature;
  std::optional<double> mean_velocity_x;  // time average of the mean streamwise velocity
  std::optional<double> pressure;         // P, force per unit length in 2D
  std::optional<double> pressure_Z;
  std::optional<double> collision_rate;
  std::optional<double> tc_fraction;
  std::optional<double> pair_loss_rate;  // energy dissipated per unit time
  std::optional<double> wall_loss_rate;
  std::optional<double> wall_momentum_rate;   // sum(-dpx) over wall collisions / t_s
  std::optional<double> wall_momentum_ratio;  // null without gravity
  std::optional<double> energy_balance_ratio;
  std::optional<double> energy_drift;  // null unless the run conserves energy
};

class RunSummary : public CollisionObserver {
 public:
  explicit RunSummary(const EngineConfig& config) : config_(config) {}

  // Whether the dynamics conserve kinetic energy, so that energy_drift measures round-off.
  static bool conserves_energy(const EngineConfig& config);

  void start_run(double kinetic_energy) { energy_start_ = kinetic_energy; }
  void begin_sampling(double time);
  void on_collision(const CollisionRecord& c) override { record(c); }
  // on_collision's sums, inline: ChannelStatistics::forward_collisions passes each collision
  // here from its own observer call, so that sampling makes one virtual call per collision.
  void record(const CollisionRecord& c) {
    if (!sampling_) return;
    if (c.tc_elastic) ++tc_elastic_;
    if (c.kind == CollisionKind::pair) {
      ++pairs_;
      virial_ += c.dx * c.dpx + c.dy * c.dpy;
      pair_loss_ += c.energy_loss;
    } else {
      ++walls_;
      wall_loss_ += c.energy_loss;
      wall_momentum_x_ -= c.dpx;
    }
  }
  void sample(const Snapshot& snapshot);
  void end_sampling(double time);
  void end_run(double kinetic_energy) { energy_end_ = kinetic_energy; }

  RunSummaryResult result() const;

  // Accumulator state for checkpoints (binary, same build).
  void save(std::ostream& out) const;
  void load(std::istream& in);

 private:
  EngineConfig config_;
  bool sampling_ = false;
  double t_begin_ = 0, t_end_ = 0;
  std::uint64_t samples_ = 0;
  double temperature_sum_ = 0, mean_vx_sum_ = 0;
  std::uint64_t pairs_ = 0, walls_ = 0, tc_elastic_ = 0;
  double virial_ = 0;  // sum of r_ij . dp_i over pair collisions
  double pair_loss_ = 0, wall_loss_ = 0;
  double wall_momentum_x_ = 0;  // sum of -dpx over wall collisions
  std::optional<double> energy_start_, energy_end_;

  // The accumulators in checkpoint order, for save and load alike.
  template <class Self, class Visit>
  static void visit_state(Self& self, Visit&& visit) {
    visit(self.sampling_), visit(self.t_begin_), visit(self.t_end_), visit(self.samples_);
    visit(self.temperature_sum_), visit(self.mean_vx_sum_), visit(self.pairs_), visit(self.walls_);
    visit(self.tc_elastic_), visit(self.virial_), visit(self.pair_loss_), visit(self.wall_loss_);
    visit(self.wall_momentum_x_), visit(self.energy_start_), visit(self.energy_end_);
  }
};

}  // namespace gpf
