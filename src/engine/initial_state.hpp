#pragma once
// Initial placement and velocities, all drawn from one seed.
#include <cstdint>
#include <vector>

#include "engine/config.hpp"

namespace gpf {

struct DiskState;

// Non-overlapping centres: a triangular lattice that fits the box (rows between the walls, or
// periodic), with the N occupied sites chosen at random. Works up to close packing of the
// lattice; throws std::invalid_argument with the achievable maximum when N disks cannot fit.
std::vector<DiskState> lattice_placement(const EngineConfig& config);

// Maxwellian velocities with zero total momentum (N > 1) and temperature exactly T0 per degree
// of freedom. Written on top of the placed disks.
void draw_maxwellian(std::vector<DiskState>& disks, double temperature, std::uint64_t seed);

// The largest number of disks lattice_placement can place in this box.
int lattice_capacity(const EngineConfig& config);

}  // namespace gpf
