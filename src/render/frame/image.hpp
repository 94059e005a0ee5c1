#pragma once
// An 8-bit RGBA image in memory, top row first (the order PNG files and people expect; GL's
// bottom-up rows are flipped once, at readback).
#include <cstdint>
#include <vector>

namespace gpf::render {

struct Rgba8 {
  std::uint8_t r = 0, g = 0, b = 0, a = 255;
  friend bool operator==(const Rgba8&, const Rgba8&) = default;
};

// A rectangle of the image in pixels, origin at the top left (as in the PNG).
struct Viewport {
  int x = 0, y = 0, width = 0, height = 0;
};

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;  // width * height * 4 bytes, row 0 at the top

  Image() = default;
  Image(int w, int h) : width(w), height(h), rgba(static_cast<std::size_t>(w) * h * 4) {}
  Rgba8 at(int x, int y) const {
    const std::uint8_t* p = &rgba[(static_cast<std::size_t>(y) * width + x) * 4];
    return {p[0], p[1], p[2], p[3]};
  }
};

}  // namespace gpf::render
