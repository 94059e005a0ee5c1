#pragma once
// What a frame looks like (frame_renderer.hpp): size, colouring, camera, backend. The scene's
// [render] keys fill this struct itself (Scene::render.frame); the caller fills in the rest from
// the other sections (bins, units, the panels' column). Without GL or FreeType, so that the scene
// library can hold it.
#include <filesystem>
#include <string>

#include "common/vocabulary.hpp"
#include "render/frame/camera.hpp"
#include "render/frame/text.hpp"

namespace gpf::render {

struct FrameOptions {
  int width = 1920, height = 1080;  // pixels
  ColorBy field = ColorBy::ux;
  ColormapChoice colormap = ColormapChoice::automatic;
  bool range_auto = true;  // else [range_lo, range_hi]
  double range_lo = 0, range_hi = 0;
  GlBackend backend = GlBackend::automatic;
  std::filesystem::path font = kDefaultFontPath;
  int bins = 18;  // strips for the bin-local mean velocity: the caller sets stats.bins
  std::string velocity_unit = "\u221a(g d)";  // shown on the colour bar of velocity fields
  CameraSpec camera;                          // what part of the channel is shown
  bool bin_lines = false;                     // dashed lines between the `bins` strips
  bool bin_numbers = false;                   // the strips' numbers (1 at y = 0) at the left
  double side_fraction = 0;  // width of a column at the right kept free for panels, of W
};

}  // namespace gpf::render
