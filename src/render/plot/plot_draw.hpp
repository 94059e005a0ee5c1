#pragma once
// Draws laid-out plot panels (plot.hpp) with cairo: onto any cairo surface (an image, an SVG or
// a PDF: figure_file.hpp), or over part of an existing RGBA image such as a movie frame. Lines,
// markers and text are anti-aliased by cairo; thin box lines and error bars sit on whole pixels
// so that a PNG stays sharp. The same panel gives the same pixels every time.
#include <filesystem>
#include <functional>
#include <vector>

#include "render/frame/image.hpp"
#include "render/frame/text.hpp"
#include "render/plot/plot.hpp"
#include "render/plot/plot_font.hpp"

typedef struct _cairo cairo_t;

namespace gpf::render {

// Draws a panel laid out by layout_plot(spec, ..., font) into cr, whose user space must be the
// image's pixels (top-left origin): its background, box, ticks, heatmap and colour bar, series,
// legend and text, blending over what is there.
void draw_plot(cairo_t* cr, const PlotSpec& spec, const PlotLayout& layout, PlotFont& font);

// Calls draw with a cairo context whose user space is image's pixels, clipped to region (and
// to the image): the region's pixels are drawn over and written back, the rest is untouched.
void draw_over_image(Image& image, const Viewport& region,
                     const std::function<void(cairo_t*)>& draw);

// Several panels in one opaque image of width x height, each spec laid out in its viewport, on
// the first spec's background. Throws FontError, std::invalid_argument (not one viewport per
// spec).
Image render_plots(const std::vector<PlotSpec>& specs, const std::vector<Viewport>& panels,
                   int width, int height, const std::filesystem::path& font = kDefaultFontPath);
// One panel filling the image.
Image render_plot(const PlotSpec& spec, int width, int height,
                  const std::filesystem::path& font = kDefaultFontPath);

// Lays out and draws specs in their panels into cr (user space: pixels of a width x height
// image) after painting it with the first spec's background, opaque.
void draw_figure(cairo_t* cr, const std::vector<PlotSpec>& specs,
                 const std::vector<Viewport>& panels, int width, int height, PlotFont& font);

}  // namespace gpf::render
