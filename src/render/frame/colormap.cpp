#include "render/frame/colormap.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

namespace gpf::render {

namespace {

// Viridis: every 8th entry (and the last) of the 256-entry table _viridis_data in matplotlib's
// lib/matplotlib/_cm_listed.py (S. van der Walt, N. Smith, E. Firing, 2015; CC0), entry i at
// t = i / 255. Linear interpolation between these 33 points stays within about 0.003 of the
// full table.
constexpr std::array<ControlPoint, 33> kViridis = {{
    {0 / 255.0, {0.267004, 0.004874, 0.329415}},   {8 / 255.0, {0.277018, 0.050344, 0.375715}},
    {16 / 255.0, {0.282327, 0.094955, 0.417331}},  {24 / 255.0, {0.282884, 0.135920, 0.453427}},
    {32 / 255.0, {0.278826, 0.175490, 0.483397}},  {40 / 255.0, {0.270595, 0.214069, 0.507052}},
    {48 / 255.0, {0.258965, 0.251537, 0.524736}},  {56 / 255.0, {0.244972, 0.287675, 0.537260}},
    {64 / 255.0, {0.229739, 0.322361, 0.545706}},  {72 / 255.0, {0.214298, 0.355619, 0.551184}},
    {80 / 255.0, {0.199430, 0.387607, 0.554642}},  {88 / 255.0, {0.185556, 0.418570, 0.556753}},
    {96 / 255.0, {0.172719, 0.448791, 0.557885}},  {104 / 255.0, {0.160665, 0.478540, 0.558115}},
    {112 / 255.0, {0.149039, 0.508051, 0.557250}}, {120 / 255.0, {0.137770, 0.537492, 0.554906}},
    {128 / 255.0, {0.127568, 0.566949, 0.550556}}, {136 / 255.0, {0.120565, 0.596422, 0.543611}},
    {144 / 255.0, {0.120638, 0.625828, 0.533488}}, {152 / 255.0, {0.132268, 0.655014, 0.519661}},
    {160 / 255.0, {0.157851, 0.683765, 0.501686}}, {168 / 255.0, {0.196571, 0.711827, 0.479221}},
    {176 / 255.0, {0.246070, 0.738910, 0.452024}}, {184 / 255.0, {0.304148, 0.764704, 0.419943}},
    {192 / 255.0, {0.369214, 0.788888, 0.382914}}, {200 / 255.0, {0.440137, 0.811138, 0.340967}},
    {208 / 255.0, {0.515992, 0.831158, 0.294279}}, {216 / 255.0, {0.595839, 0.848717, 0.243329}},
    {224 / 255.0, {0.678489, 0.863742, 0.189503}}, {232 / 255.0, {0.762373, 0.876424, 0.137064}},
    {240 / 255.0, {0.845561, 0.887322, 0.099702}}, {248 / 255.0, {0.926106, 0.897330, 0.104071}},
    {255 / 255.0, {0.993248, 0.906157, 0.143936}},
}};

// Smooth cool-warm: K. Moreland, "Diverging Color Maps for Scientific Visualization" (ISVC
// 2009), table smooth-cool-warm-table-float-0032.csv from kennethmoreland.com/color-advice,
// rounded to 6 decimals; entry i at t = i / 31. Blue through neutral grey to red, equal
// lightness steps on both sides, so the sign of a value reads at a glance.
constexpr std::array<ControlPoint, 32> kCoolwarm = {{
    {0 / 31.0, {0.334791, 0.283084, 0.756495}},  {1 / 31.0, {0.369439, 0.340869, 0.805751}},
    {2 / 31.0, {0.404259, 0.397362, 0.850388}},  {3 / 31.0, {0.439372, 0.452372, 0.889933}},
    {4 / 31.0, {0.474847, 0.505584, 0.923973}},  {5 / 31.0, {0.510694, 0.556623, 0.952158}},
    {6 / 31.0, {0.546862, 0.605090, 0.974207}},  {7 / 31.0, {0.583241, 0.650575, 0.989906}},
    {8 / 31.0, {0.619660, 0.692675, 0.999114}},  {9 / 31.0, {0.655898, 0.731001, 1.000000}},
    {10 / 31.0, {0.691685, 0.765183, 0.997840}}, {11 / 31.0, {0.726713, 0.794877, 0.987428}},
    {12 / 31.0, {0.760645, 0.819770, 0.970660}}, {13 / 31.0, {0.793117, 0.839582, 0.947736}},
    {14 / 31.0, {0.823755, 0.854072, 0.918918}}, {15 / 31.0, {0.852174, 0.863036, 0.884521}},
    {16 / 31.0, {0.880463, 0.857749, 0.842569}}, {17 / 31.0, {0.906422, 0.838303, 0.795442}},
    {18 / 31.0, {0.926834, 0.813465, 0.746639}}, {19 / 31.0, {0.941629, 0.783445, 0.696660}},
    {20 / 31.0, {0.950755, 0.748485, 0.645988}}, {21 / 31.0, {0.954188, 0.708847, 0.595086}},
    {22 / 31.0, {0.951932, 0.664807, 0.544391}}, {23 / 31.0, {0.944028, 0.616639, 0.494313}},
    {24 / 31.0, {0.930549, 0.564595, 0.445230}}, {25 / 31.0, {0.911610, 0.508868, 0.397489}},
    {26 / 31.0, {0.887364, 0.449529, 0.351402}}, {27 / 31.0, {0.858004, 0.386405, 0.307251}},
    {28 / 31.0, {0.823760, 0.318785, 0.265284}}, {29 / 31.0, {0.784905, 0.244588, 0.225721}},
    {30 / 31.0, {0.741745, 0.156901, 0.188760}}, {31 / 31.0, {0.694626, 0.002965, 0.154582}},
}};

}  // namespace

const Colormap& Colormap::viridis() {
  static const Colormap map("viridis", kViridis, false);
  return map;
}

const Colormap& Colormap::coolwarm() {
  static const Colormap map("coolwarm", kCoolwarm, true);
  return map;
}

Rgb Colormap::at(double t) const {
  if (std::isnan(t)) return {0.5, 0.5, 0.5};
  if (t <= points_.front().t) return points_.front().colour;
  if (t >= points_.back().t) return points_.back().colour;
  // First control point beyond t; the one before it is at or below t.
  const auto hi = std::upper_bound(points_.begin(), points_.end(), t,
                                   [](double v, const ControlPoint& p) { return v < p.t; });
  const auto lo = hi - 1;
  const double f = (t - lo->t) / (hi->t - lo->t);
  auto mix = [f](double a, double b) { return a + f * (b - a); };
  return {mix(lo->colour.r, hi->colour.r), mix(lo->colour.g, hi->colour.g),
          mix(lo->colour.b, hi->colour.b)};
}

Rgb Colormap::map(double value, double lo, double hi) const {
  const double t = hi == lo ? 0.5 : (value - lo) / (hi - lo);
  return at(t);
}

Rgba8 Colormap::map8(double value, double lo, double hi, std::uint8_t alpha) const {
  return to_rgba8(map(value, lo, hi), alpha);
}

Rgba8 to_rgba8(const Rgb& c, std::uint8_t alpha) {
  auto q = [](double v) {
    return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0));
  };
  return {q(c.r), q(c.g), q(c.b), alpha};
}

}  // namespace gpf::render
