// WaveField: the area of each disk split exactly among columns (closed form of circle
// segments), conservation of area and flux per row, bands, the periodic and moving columns,
// the bounded ring of rows and its checkpoint.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/simulation.hpp"
#include "stats/wave_field.hpp"

namespace gpf {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kArea = kPi / 4;

WaveFieldConfig config(double length, double width, double column_width) {
  WaveFieldConfig c;
  c.length = length;
  c.width = width;
  c.settings.column_width = column_width;
  return c;
}

// Fraction of a disk of diameter 1 left of a cut at offset u from its centre (the closed form).
double left_of_cut(double u) {
  const double r = 0.5;
  if (u <= -r) return 0;
  if (u >= r) return 1;
  return 0.5 + (u * std::sqrt(r * r - u * u) + r * r * std::asin(u / r)) / (kPi * r * r);
}

// The share of a disk at x in column c of width dx, periodic images included.
double expected_share(double x, int c, double dx, double length) {
  double share = 0;
  for (int image = -1; image <= 1; ++image) {
    const double lo = c * dx + image * length - x, hi = (c + 1) * dx + image * length - x;
    share += left_of_cut(hi) - left_of_cut(lo);
  }
  return share;
}

// Shares of the disk in each column of row `row` of band 0, from nu = area / (dx W).
std::vector<double> shares(const WaveField& f, std::size_t row) {
  const std::vector<double> nu = f.nu(0);
  const int n = f.columns();
  std::vector<double> out(n);
  for (int c = 0; c < n; ++c) out[c] = nu[row * n + c] * f.dx() * f.config().width / kArea;
  return out;
}

TEST(WaveField, SplitMatchesTheClosedFormOfCircleSegments) {
  // Requested widths 0.3 (several columns per disk), 0.7 (both edges of a column may cut), 1
  // with dx just below and just above d, 2.5; the lengths make dx irrational-looking.
  struct Case {
    double length, column_width;
  };
  for (const Case k :
       {Case{37.3, 0.3}, Case{37.3, 0.7}, Case{36.7, 1}, Case{37.3, 1}, Case{37.3, 2.5}}) {
    WaveField f(config(k.length, 9, k.column_width));
    const double dx = f.dx(), L = k.length;
    std::vector<double> xs;
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(0, L);
    for (int i = 0; i < 400; ++i) xs.push_back(u(rng));
    // Edges, a radius from edges, near both ends of the channel.
    for (int c : {0, 1, 5, f.columns() - 1}) {
      for (double off : {0.0, 1e-13, -1e-13, 0.5, -0.5, 0.25, -0.499999, 0.5000001}) {
        const double x = c * dx + off;
        if (x >= 0 && x < L) xs.push_back(x);
      }
    }
    xs.push_back(std::nextafter(L, 0.0));
    for (std::size_t i = 0; i < xs.size(); ++i) {
      const DiskState d{xs[i], 4.5, 0, 0};
      f.sample(double(i), {&d, 1});
    }
    double worst = 0;
    for (std::size_t i = 0; i < xs.size(); ++i) {
      const std::vector<double> got = shares(f, i);
      for (int c = 0; c < f.columns(); ++c)
        worst = std::max(worst, std::fabs(got[c] - expected_share(xs[i], c, dx, L)));
    }
    EXPECT_LT(worst, 1e-12) << "column width " << k.column_width << ", dx " << dx;
  }
}

TEST(WaveField, DiskOnAColumnEdgeIsSplitInHalves) {
  WaveField f(config(20, 5, 2));  // dx = 2, 10 columns
  ASSERT_EQ(f.columns(), 10);
  const DiskState on_edge{6.0, 2.5, 0, 0}, at_zero{0.0, 2.5, 0, 0};
  f.sample(0, {&on_edge, 1});
  f.sample(1, {&at_zero, 1});
  std::vector<double> s = shares(f, 0);
  EXPECT_NEAR(s[2], 0.5, 1e-15);
  EXPECT_NEAR(s[3], 0.5, 1e-15);
  s = shares(f, 1);  // x = 0 is the edge between the last column and the first
  EXPECT_NEAR(s[9], 0.5, 1e-15);
  EXPECT_NEAR(s[0], 0.5, 1e-15);
}

TEST(WaveField, ColumnsWrapAtTheEndsOfTheChannel) {
  for (double column_width : {0.3, 1.0, 2.5}) {
    WaveField f(config(30, 5, column_width));
    const int n = f.columns();
    const DiskState near_zero{0.2, 2.5, 0, 0}, near_end{30 - 0.2, 2.5, 0, 0};
    f.sample(0, {&near_zero, 1});
    f.sample(1, {&near_end, 1});
    // 0.2 from the edge at x = 0 = L: the part beyond it lies in the other end's column.
    const double beyond = 1 - left_of_cut(0.2);
    const std::vector<double> a = shares(f, 0), b = shares(f, 1);
    EXPECT_NEAR(a[n - 1], expected_share(0.2, n - 1, f.dx(), 30), 1e-12);
    EXPECT_NEAR(b[0], expected_share(30 - 0.2, 0, f.dx(), 30), 1e-12);
    if (column_width >= 1) {
      EXPECT_NEAR(a[n - 1], beyond, 1e-12) << column_width;
      EXPECT_NEAR(b[0], beyond, 1e-12) << column_width;
    }
  }
}

// Disks at random places in a channel, Maxwellian-ish velocities about a mean flow.
std::vector<DiskState> random_disks(int n, double length, double width, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(0, length), uy(0.5, width - 0.5);
  std::normal_distribution<double> v(0, 1);
  std::vector<DiskState> d(n);
  for (auto& s : d) s = {ux(rng), uy(rng), 7 + v(rng), v(rng)};
  return d;
}

TEST(WaveField, AreaAndFluxAreConservedInEveryRow) {
  const double L = 211.3, W = 17;
  for (double column_width : {0.3, 0.7, 1.0, 2.5}) {
    WaveFieldConfig c = config(L, W, column_width);
    c.settings.bands = {{1, 3}, {4, 15}, {16, 18}};
    c.frame_velocity = 6.3;
    c.origin_time = 1.5;
    WaveField f(c);
    constexpr int kDisks = 2001, kRows = 5;  // an odd count: the vector kernel's tail
    std::vector<double> sum_vx;
    for (int k = 0; k < kRows; ++k) {
      const auto d = random_disks(kDisks, L, W, 10 + k);
      double s = 0;
      for (const auto& disk : d) s += disk.vx;
      sum_vx.push_back(s);
      f.sample(0.37 * k, d);
    }
    const int n = f.columns();
    const std::vector<double> nu = f.nu(0), j = f.j(0);
    for (int k = 0; k < kRows; ++k) {
      double area = 0, flux = 0;
      for (int col = 0; col < n; ++col) {
        area += nu[k * n + col] * f.dx() * W;
        flux += j[k * n + col] * f.dx() * W;
      }
      EXPECT_NEAR(area, kDisks * kArea, 1e-12 * kDisks) << column_width << " row " << k;
      EXPECT_NEAR(flux, kArea * sum_vx[k], 1e-12 * kDisks * 10) << column_width << " row " << k;
    }
    // The bands partition the width: their areas add up to band 0's.
    const std::vector<double> a = f.nu(1), b = f.nu(2), e = f.nu(3);
    for (int k = 0; k < kRows; ++k) {
      double total = 0;
      for (int col = 0; col < n; ++col) {
        const std::size_t i = std::size_t(k) * n + col;
        total +=
            (a[i] * f.band_height(1) + b[i] * f.band_height(2) + e[i] * f.band_height(3)) * f.dx();
      }
      EXPECT_NEAR(total, kDisks * kArea, 1e-12 * kDisks);
    }
  }
}

TEST(WaveField, FluxIsTheAreaFractionTimesTheLabVelocity) {
  WaveFieldConfig c = config(40, 8, 1);
  c.frame_velocity = 3;  // the columns move; the velocity stays the lab's
  WaveField f(c);
  const DiskState d{12.3, 4, 5.5, -1};
  f.sample(0.7, {&d, 1});
  const std::vector<double> nu = f.nu(0), j = f.j(0);
  for (std::size_t i = 0; i < nu.size(); ++i) EXPECT_DOUBLE_EQ(j[i], nu[i] * 5.5);
}

TEST(WaveField, DisksJoinTheBandsOfTheirBins) {
  for (const bool periodic : {false, true}) {
    WaveFieldConfig c = config(30, 12, 1);
    c.bins = 6;  // h = 2
    c.periodic_y = periodic;
    c.settings.bands = {{1, 2}, {3, 3}, {5, 6}};
    WaveField f(c);
    ASSERT_EQ(f.bands(), 4);
    EXPECT_EQ(f.band_bins(0), (std::pair<int, int>{1, 6}));
    EXPECT_EQ(f.band_bins(2), (std::pair<int, int>{3, 3}));
    EXPECT_DOUBLE_EQ(f.band_height(0), 12);
    EXPECT_DOUBLE_EQ(f.band_height(1), 4);
    EXPECT_DOUBLE_EQ(f.band_height(3), 4);
    // Bins (0-based) 0-1 are band 1, 2 band 2, 4-5 band 3. y = 4 is the first value of bin 2
    // (floor(4 / 2)); 7 lies in bin 3, in no band but the whole; -0.1 is clamped into bin 0
    // between walls and wraps into bin 5 when periodic; W is clamped into bin 5 between walls
    // and wraps into bin 0 when periodic.
    const std::vector<DiskState> disks = {{1.5, 0.5, 0, 0}, {4.5, 4.0, 0, 0},   {7.5, 5.99, 0, 0},
                                          {10.5, 7, 0, 0},  {13.5, -0.1, 0, 0}, {16.5, 12, 0, 0}};
    f.sample(0, disks);
    auto count = [&](int band) {
      const std::vector<double> nu = f.nu(band);
      double area = 0;
      for (double v : nu) area += v * f.dx() * f.band_height(band);
      return area / kArea;
    };
    EXPECT_NEAR(count(0), 6, 1e-12);
    EXPECT_NEAR(count(1), 2, 1e-12);  // 0.5, and -0.1 between walls or W when periodic
    EXPECT_NEAR(count(2), 2, 1e-12);  // 4.0, 5.99
    EXPECT_NEAR(count(3), 1, 1e-12);  // W between walls or -0.1 when periodic
  }
}

// The row of a disk at rest at x0, with columns moving at V from t0, is the lab-frame row of a
// disk at x0 - V (t - t0): it drifts backwards through the columns.
TEST(WaveField, ColumnsMoveWithTheFrame) {
  const double L = 50, V = 2.5, t0 = 10, x0 = 20.25;
  WaveFieldConfig moving = config(L, 6, 1);
  moving.frame_velocity = V;
  moving.origin_time = t0;
  WaveField f(moving), lab(config(L, 6, 1));
  std::vector<double> expected_x;
  for (int k = 0; k < 40; ++k) {
    const double t = t0 - 3 + 0.7 * k;
    const DiskState at_rest{x0, 3, 0, 0};
    f.sample(t, {&at_rest, 1});
    double x = std::fmod(x0 - V * (t - t0), L);
    if (x < 0) x += L;
    const DiskState seen{x, 3, 0, 0};
    lab.sample(t, {&seen, 1});
  }
  const std::vector<double> a = f.nu(0), b = lab.nu(0);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_NEAR(a[i], b[i], 1e-12) << i;
  // And a disk moving with the frame stays in its column.
  WaveField g(moving);
  for (int k = 0; k < 10; ++k) {
    const double t = t0 + 1.3 * k;
    const DiskState riding{std::fmod(x0 + V * (t - t0), L), 3, V, 0};
    g.sample(t, {&riding, 1});
  }
  const std::vector<double> r = g.nu(0);
  const int n = g.columns();
  for (int k = 1; k < 10; ++k)
    for (int c = 0; c < n; ++c) EXPECT_NEAR(r[k * n + c], r[c], 1e-12);
}

TEST(WaveField, RingKeepsTheNewestRowsInOrder) {
  WaveFieldConfig c = config(20, 5, 1);
  c.settings.bands = {{2, 5}};
  const std::size_t row_bytes = 2 * 2 * 20 * sizeof(double) + 16;  // 2 bands, nu and j
  c.settings.max_megabytes = (5 * row_bytes + row_bytes / 2) / 1e6;
  WaveField ring(c);
  c.settings.max_megabytes = 100 * row_bytes / 1e6;
  WaveField all(c);
  EXPECT_EQ(ring.max_rows(), 5u);
  for (int k = 0; k < 12; ++k) {
    const auto d = random_disks(50, 20, 5, k);
    ring.sample(k * 0.5, d);
    all.sample(k * 0.5, d);
  }
  EXPECT_EQ(ring.rows(), 5u);
  EXPECT_EQ(ring.samples(), 12u);
  EXPECT_EQ(ring.rows_dropped(), 7u);
  EXPECT_EQ(ring.times(), (std::vector<double>{3.5, 4, 4.5, 5, 5.5}));
  EXPECT_EQ(ring.sample_indices(), (std::vector<std::int64_t>{7, 8, 9, 10, 11}));
  for (int band = 0; band < 2; ++band) {
    const std::vector<double> a = all.nu(band), r = ring.nu(band);
    const std::vector<double> last(a.end() - 5 * 20, a.end());
    EXPECT_EQ(r, last) << band;
    const std::vector<double> aj = all.j(band), rj = ring.j(band);
    EXPECT_EQ(rj, std::vector<double>(aj.end() - 5 * 20, aj.end())) << band;
  }
}

TEST(WaveField, SavedAndLoadedFieldContinuesAsIfNeverStopped) {
  WaveFieldConfig c = config(33.3, 7, 1);
  c.settings.bands = {{1, 4}};
  c.frame_velocity = 1.7;
  c.settings.max_megabytes =
      6 * (2 * 2 * 33 * sizeof(double) + 16) / 1e6;  // the ring has wrapped at the save
  WaveField original(c), restored(c);
  for (int k = 0; k < 9; ++k) original.sample(k, random_disks(80, 33.3, 7, k));
  std::stringstream state;
  original.save(state);
  restored.load(state);
  for (int k = 9; k < 15; ++k) {
    const auto d = random_disks(80, 33.3, 7, k);
    original.sample(k, d);
    restored.sample(k, d);
  }
  for (int band = 0; band < 2; ++band) {
    EXPECT_EQ(original.nu(band), restored.nu(band));
    EXPECT_EQ(original.j(band), restored.j(band));
  }
  EXPECT_EQ(original.times(), restored.times());
  EXPECT_EQ(original.sample_indices(), restored.sample_indices());
  EXPECT_EQ(original.rows_dropped(), restored.rows_dropped());

  std::stringstream again;
  original.save(again);
  const std::string bytes = again.str();
  WaveFieldConfig other = c;
  other.settings.column_width = 2;
  WaveField different(other);
  std::stringstream in(bytes);
  EXPECT_THROW(different.load(in), std::runtime_error);
  std::stringstream truncated(bytes.substr(0, bytes.size() / 2));
  WaveField same(c);
  EXPECT_THROW(same.load(truncated), std::runtime_error);
}

TEST(WaveField, BadConfigurationsAreRefusedByName) {
  const auto expect_refused = [](WaveFieldConfig c, const std::string& field) {
    try {
      WaveField f(c);
      ADD_FAILURE() << field << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  const WaveFieldConfig good = config(30, 10, 1);
  EXPECT_NO_THROW(WaveField{good});
  WaveFieldConfig c = good;
  c.length = 0;
  expect_refused(c, "length");
  c = good, c.width = -1;
  expect_refused(c, "width");
  c = good, c.bins = 0;
  expect_refused(c, "bins");
  c = good, c.settings.column_width = 0;
  expect_refused(c, "column_width");
  c = good, c.settings.column_width = std::nan("");
  expect_refused(c, "column_width");
  c = good, c.settings.column_width = 1e-9;
  expect_refused(c, "column_width");
  c = good, c.settings.bands = {{0, 3}};
  expect_refused(c, "band 1");
  c = good, c.settings.bands = {{1, 3}, {5, 4}};
  expect_refused(c, "band 2");
  c = good, c.settings.bands = {{1, 19}};
  expect_refused(c, "band 1");
  c = good, c.every = -1;
  expect_refused(c, "every");
  c = good, c.frame_velocity = INFINITY;
  expect_refused(c, "frame_velocity");
  c = good, c.origin_time = std::nan("");
  expect_refused(c, "origin_time");
  c = good, c.settings.max_megabytes = 1e-4;
  expect_refused(c, "max_megabytes");
}

TEST(WaveField, TimesMustNotDecrease) {
  WaveField f(config(30, 10, 1));
  const DiskState d{3, 3, 0, 0};
  f.sample(2, {&d, 1});
  f.sample(2, {&d, 1});
  EXPECT_THROW(f.sample(1.5, {&d, 1}), std::invalid_argument);
  EXPECT_EQ(f.rows(), 2u);
}

// What the run will do: states_at between syncs, the field fed in the engine's storage order.
TEST(WaveField, FieldOfASimulationConservesArea) {
  EngineConfig e;
  e.particles = 400;
  e.width = 15;
  e.length = 400 * kPi / (4 * 0.3 * 15);
  Simulation sim(e);
  sim.advance_to(5);
  WaveFieldConfig c = config(e.length, e.width, 1);
  c.frame_velocity = sim.frame_velocity();
  c.origin_time = sim.time();
  WaveField f(c);
  std::vector<DiskState> states;
  for (int k = 1; k <= 20; ++k) {
    const double t = 5 + 0.05 * k;
    sim.advance_to(t);
    sim.states_at(t, states);
    f.sample(t, states);
  }
  const std::vector<double> nu = f.nu(0);
  const int n = f.columns();
  for (int k = 0; k < 20; ++k) {
    double area = 0;
    for (int col = 0; col < n; ++col) area += nu[k * n + col] * f.dx() * e.width;
    EXPECT_NEAR(area, e.particles * kArea, 1e-11);
  }
}

}  // namespace
}  // namespace gpf
