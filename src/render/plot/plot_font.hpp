#pragma once
// The font of the plots: a TrueType file opened with FreeType and drawn through cairo, so that a
// label measured for the layout is drawn at exactly that width on every surface (PNG pixels,
// SVG, PDF). Text markup as in markup_runs (text.hpp): "u_x" has a subscript x. Outlines are
// unhinted and metrics linear in the size, so a layout scales with the image.
#include <filesystem>
#include <memory>
#include <string_view>

#include "render/frame/image.hpp"
#include "render/frame/text.hpp"  // FontError, TextExtent, kDefaultFontPath

typedef struct _cairo cairo_t;

namespace gpf::render {

class PlotFont {
 public:
  // Opens a TrueType/OpenType file; throws FontError naming path if it is missing or unreadable.
  explicit PlotFont(const std::filesystem::path& path = kDefaultFontPath);
  ~PlotFont();
  PlotFont(const PlotFont&) = delete;
  PlotFont& operator=(const PlotFont&) = delete;

  // The size of utf8 set at px (the em height in pixels): advance width rounded up, and the
  // font's ascent and descent (not the string's, so lines align), rounded.
  TextExtent measure(std::string_view utf8, int px);
  // The exact advance width.
  double width(std::string_view utf8, int px);
  // Draws utf8 with its left end at x and its baseline at y in cr's user space, turned by angle
  // (radians, clockwise on the image) about that point: 0 horizontal, kUpwards reading from
  // the bottom to the top (a y axis label).
  void draw(cairo_t* cr, double x, double y, std::string_view utf8, int px, Rgba8 colour,
            double angle = 0);
  static constexpr double kUpwards = -1.5707963267948966;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace gpf::render
