#pragma once
// A horizontal colour bar drawn on the CPU into a frame after readback: the colour map's
// gradient from lo (left end) to hi (right end), tick marks at round values with their labels,
// and a title (field and unit) centred below.
#include <string>
#include <string_view>
#include <vector>

#include "render/frame/colormap.hpp"
#include "render/frame/image.hpp"
#include "render/frame/text.hpp"

namespace gpf::render {

// Round tick values (1, 2 or 5 times a power of ten apart) inside [lo, hi], about target of
// them; step receives their spacing.
std::vector<double> nice_ticks(double lo, double hi, int target, double* step = nullptr);
// A tick value with as many decimals as its step needs, a real minus sign, and no "-0".
std::string tick_label(double value, double step);
// "10⁻³", "10⁰", "10²": the decade's label with superscript digits.
std::string decade_label(int exponent);

struct ColorbarStyle {
  int tick_px = 20;   // font size of the tick labels
  int title_px = 24;  // font size of the title
  Rgba8 text{235, 235, 235, 255};
  bool decades = false;  // lo and hi are log10 of the values: ticks at whole decades, "10⁻³"
};

// The ticks of a bar over [lo, hi]: where they are, in the bar's units (log10 of the values when
// decades is set), and their labels. Linear: round values (nice_ticks). Decades: whole decades
// where the bar spans several, else 1, 2 and 5 times them, else round values on the log scale.
struct BarTicks {
  std::vector<double> at;
  std::vector<std::string> labels;
};
BarTicks colorbar_ticks(double lo, double hi, bool decades);

// How far ticks hang below a bar of that height.
int colorbar_tick_length(int bar_height);

// Draws the bar with its gradient filling bar exactly (column i has the colour of
// t = (i + 0.5) / bar.width), ticks and labels below it and the title below those. Returns the
// rectangle the title's text was drawn into.
Viewport draw_colorbar(Image& image, Font& font, const Colormap& map, double lo, double hi,
                       const Viewport& bar, std::string_view title, const ColorbarStyle& style);

// Height below the bar that draw_colorbar needs for ticks, labels and title.
int colorbar_extra_height(const ColorbarStyle& style, int bar_height);

// Fills a rectangle of the image with one opaque colour, clipped.
void fill_rect(Image& image, const Viewport& r, Rgba8 colour);

}  // namespace gpf::render
