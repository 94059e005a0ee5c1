#pragma once
// Text for frame overlays: glyphs rasterised by FreeType on the CPU and blended straight into an
// RGBA Image after readback. Why not a GL glyph atlas: a frame carries a few dozen glyphs, which
// FreeType renders in well under a millisecond, and CPU blending keeps the pixels identical on
// every GL backend.
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "render/frame/image.hpp"

namespace gpf::render {

// The font every frame uses unless told otherwise (Debian: fonts-dejavu-core).
inline constexpr char kDefaultFontPath[] = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

// Thrown when a font cannot be opened; the message names its path.
class FontError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct TextExtent {
  int width = 0;    // advance width of the whole string, pixels
  int ascent = 0;   // above the baseline (the font's, not the string's, so lines align)
  int descent = 0;  // below the baseline, positive
};

// Text markup, shared by every text renderer (Font here, PlotFont of the plots): '_' makes the
// letters and digits after it a subscript, as in "u_x" or "beta_w"; "_{...}" makes the braced
// text one. A string cut into runs of normal and subscript text, in order (invalid UTF-8 bytes
// dropped); a subscript is set at kSubscriptScale of the size, its baseline kSubscriptDrop of
// the size lower.
struct MarkupRun {
  std::string utf8;
  bool sub = false;
};
std::vector<MarkupRun> markup_runs(std::string_view utf8);
inline constexpr double kSubscriptScale = 0.7, kSubscriptDrop = 0.22;

class Font {
 public:
  // Opens a TrueType/OpenType file; throws FontError naming path if it is missing or unreadable.
  explicit Font(const std::filesystem::path& path);
  ~Font();
  Font(const Font&) = delete;
  Font& operator=(const Font&) = delete;

  const std::filesystem::path& path() const { return path_; }

  // Size of utf8 (with markup, see markup_runs) set at pixel_size (the em height in pixels).
  TextExtent measure(std::string_view utf8, int pixel_size);
  // Draws utf8 with its left end at x and its baseline at row baseline, blending colour over the
  // image by glyph coverage; clipped to the image.
  void draw(Image& image, int x, int baseline, std::string_view utf8, int pixel_size, Rgba8 colour);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::filesystem::path path_;
};

}  // namespace gpf::render
