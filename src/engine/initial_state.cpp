#include "engine/initial_state.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>

#include "engine/simulation.hpp"

namespace gpf {
namespace {

// Nearest-neighbour distances on the lattice stay at least this far above d, so that round-off
// never starts a run with a contact.
constexpr double kClearance = 1.0 + 1e-9;

struct Lattice {
  int rows = 0, cols = 0;
  double row_spacing = 0, col_spacing = 0;
  bool periodic_y = false;
  double width = 0;
  long capacity() const { return static_cast<long>(rows) * cols; }
  double y(int r) const {
    if (periodic_y) return (r + 0.5) * row_spacing;
    return rows == 1 ? 0.5 * width : std::min(0.5 + r * row_spacing, width - 0.5);
  }
  // Odd rows shifted by half a column: a triangular lattice when the rows are close enough.
  double x(int r, int c) const { return (c + 0.25 + 0.5 * (r % 2)) * col_spacing; }
};

// The triangular-ish lattice with the most sites whose nearest neighbours are all >= d apart.
Lattice best_lattice(const EngineConfig& cfg) {
  const bool periodic_y = cfg.boundary_y == BoundaryY::periodic;
  const double span = periodic_y ? cfg.width : cfg.width - 1.0;  // room for centres
  Lattice best;
  const int max_rows = static_cast<int>(span / (0.5 * kClearance)) + 2;
  for (int rows = 1; rows <= max_rows; ++rows) {
    double ay;
    if (periodic_y)
      ay = cfg.width / rows;
    else
      ay = rows == 1 ? 0.0 : span / (rows - 1);
    // Rows two apart must clear d; with periodic y and an odd row count, the first and last row
    // share their shift and sit ay apart.
    if (rows >= 3 && 2 * ay < kClearance) continue;
    if (periodic_y && rows % 2 == 1 && rows > 1 && ay < kClearance) continue;
    double ax = kClearance;
    if (rows > 1 && ay < kClearance)
      ax = std::max(ax, 2.0 * std::sqrt(kClearance * kClearance - ay * ay));
    const int cols = static_cast<int>(std::floor(cfg.length / ax));
    if (cols < 1) continue;
    Lattice l{rows, cols, ay, cfg.length / cols, periodic_y, cfg.width};
    if (l.capacity() > best.capacity()) best = l;
  }
  return best;
}

std::uint64_t splitmix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// Uniform in (0, 1): never 0, so that log() in Box-Muller is finite. Written out instead of
// std::uniform_real_distribution, whose output is not specified bit for bit across libraries.
double uniform01(std::mt19937_64& rng) {
  return ((rng() >> 11) + 0.5) * 0x1.0p-53;
}

}  // namespace

int lattice_capacity(const EngineConfig& config) {
  // Capped at the largest N a scene may ask for, so that "holds only ..." is never the cap.
  return static_cast<int>(
      std::min<long>(best_lattice(config).capacity(), std::numeric_limits<int>::max()));
}

std::vector<DiskState> lattice_placement(const EngineConfig& config) {
  const Lattice lat = best_lattice(config);
  if (lat.capacity() < config.particles)
    throw std::invalid_argument("cannot place " + std::to_string(config.particles) +
                                " disks without overlap; this box holds at most " +
                                std::to_string(lat.capacity()));
  std::mt19937_64 rng(splitmix64(config.seed ^ 0x706c6163656d656eULL));
  std::vector<long> sites(lat.capacity());
  std::iota(sites.begin(), sites.end(), 0L);
  // Partial Fisher-Yates: the first N sites are a uniform random subset.
  for (int k = 0; k < config.particles; ++k) {
    const long pick = k + static_cast<long>(uniform01(rng) * (sites.size() - k));
    std::swap(sites[k], sites[std::min<long>(pick, sites.size() - 1)]);
  }
  sites.resize(config.particles);
  std::sort(sites.begin(), sites.end());  // keep neighbours near in memory
  std::vector<DiskState> disks;
  disks.reserve(sites.size());
  for (long s : sites) {
    const int r = static_cast<int>(s / lat.cols), c = static_cast<int>(s % lat.cols);
    disks.push_back({lat.x(r, c), lat.y(r), 0.0, 0.0});
  }
  return disks;
}

void draw_maxwellian(std::vector<DiskState>& disks, double temperature, std::uint64_t seed) {
  std::mt19937_64 rng(splitmix64(seed ^ 0x76656c6f63697479ULL));
  for (auto& d : disks) {
    const double r = std::sqrt(-2.0 * std::log(uniform01(rng)));
    const double phi = 2.0 * M_PI * uniform01(rng);
    d.vx = r * std::cos(phi);
    d.vy = r * std::sin(phi);
  }
  const double n = static_cast<double>(disks.size());
  if (disks.size() > 1) {
    double mx = 0, my = 0;
    for (const auto& d : disks) mx += d.vx, my += d.vy;
    mx /= n, my /= n;
    for (auto& d : disks) d.vx -= mx, d.vy -= my;
  }
  double sum2 = 0;
  for (const auto& d : disks) sum2 += d.vx * d.vx + d.vy * d.vy;
  if (sum2 <= 0) return;
  const double scale = std::sqrt(2.0 * n * temperature / sum2);
  for (auto& d : disks) d.vx *= scale, d.vy *= scale;
}

}  // namespace gpf
