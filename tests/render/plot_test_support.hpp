#pragma once
// The plot tests' helper: a spec drawn into a PNG's pixels, with the layout those pixels follow.
#include <cstdlib>
#include <filesystem>
#include <string>

#include "render/output/png_writer.hpp"
#include "render/plot/plot.hpp"
#include "render/plot/plot_draw.hpp"

namespace gpf_test {

struct Drawn {
  gpf::render::Image image;
  gpf::render::PlotLayout layout;
};

// To look at the panels: GPF_TEST_PLOT_DIR=/tmp/x build/test_render --gtest_filter='Plot*'
// writes each as <title>.png there.
inline Drawn draw(const gpf::render::PlotSpec& spec, int w, int h) {
  Drawn out;
  out.image = gpf::render::render_plot(spec, w, h);
  if (const char* dir = std::getenv("GPF_TEST_PLOT_DIR"))
    gpf::render::write_png(std::filesystem::path(dir) / (spec.title + ".png"), out.image);
  gpf::render::PlotFont font;
  out.layout = gpf::render::layout_plot(spec, {0, 0, w, h}, font);
  return out;
}

}  // namespace gpf_test
