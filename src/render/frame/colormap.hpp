#pragma once
// Perceptual colour maps from tabulated control points, linearly interpolated in sRGB: viridis
// (sequential, for magnitudes and densities) and Moreland's smooth cool-warm (diverging, for
// signed fields such as fluctuating velocities).
#include <span>
#include <string_view>

#include "render/frame/image.hpp"

namespace gpf::render {

struct Rgb {
  double r = 0, g = 0, b = 0;  // in [0, 1]
};

struct ControlPoint {
  double t;  // position in [0, 1]
  Rgb colour;
};

class Colormap {
 public:
  static const Colormap& viridis();
  static const Colormap& coolwarm();

  std::string_view name() const { return name_; }
  std::span<const ControlPoint> control_points() const { return points_; }
  bool diverging() const { return diverging_; }

  // Colour at t in [0, 1], clamped outside; NaN gives mid grey, so a missing value is visible
  // but not mistaken for an extreme.
  Rgb at(double t) const;
  // value mapped linearly from [lo, hi] to [0, 1], then at(); hi < lo reverses the map and
  // lo == hi gives the middle colour.
  Rgb map(double value, double lo, double hi) const;
  Rgba8 map8(double value, double lo, double hi, std::uint8_t alpha = 255) const;

  Colormap(std::string_view name, std::span<const ControlPoint> points, bool diverging)
      : name_(name), points_(points), diverging_(diverging) {}

 private:
  std::string_view name_;
  std::span<const ControlPoint> points_;
  bool diverging_;
};

Rgba8 to_rgba8(const Rgb& c, std::uint8_t alpha = 255);

}  // namespace gpf::render
