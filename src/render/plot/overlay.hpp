#pragma once
// Live overlay panels burned into frames: P(u_x / sigma) and P(u_y / sigma) of chosen bins on a
// log axis with the Gaussian for reference, and the U_x, T and nu profiles across the channel,
// all over the sliding window of recent frames (window_stats.hpp); and nu(x) along the channel
// in the current frame, where density waves show as it is drawn. Panels without a position
// are stacked in the frame's side column; others sit where the scene puts them, over the
// channel, on a translucent background. Laid out with the plot module (plot.hpp) and drawn with
// cairo into the frame's image after readback (plot_draw.hpp); type is sized from the frame's
// height (PlotStyle::overlay), so that it reads alike at 640x360 and at 1080p.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "common/vocabulary.hpp"
#include "render/frame/frame_renderer.hpp"
#include "render/frame/window_stats.hpp"
#include "render/plot/plot.hpp"
#include "render/plot/plot_font.hpp"

namespace gpf::render {

// The width of the side column, as a fraction of the frame width: 0 when every panel has its
// own position, else kSideFraction.
inline constexpr double kSideFraction = 0.3;
double side_fraction(const std::vector<Panel>& panels);

// Where each panel goes in a frame of width x height whose side column is `side`: positioned
// panels at their fractions, the others stacked top to bottom in the column, equally tall, at
// most as tall as 3/4 of the column's width.
std::vector<Viewport> place_panels(const std::vector<Panel>& panels, int width, int height,
                                   const Viewport& side);

// The nu_x panel of frame s: the area fraction of all disks in round(L) columns (about 1 d wide,
// 2 ... 4096 of them) along x measured from offset (the co-moving camera's, so that it lines up
// with the disks drawn; axis "x − X(t)" when comoving), each disk split exactly among the
// columns it overlaps (band_area_fraction of spacetime.hpp over the whole width): a line
// through the column centres over [0, L] on a fixed axis [0, close packing], its mean (the
// channel's nu) dashed and in the title.
// frame_height: the movie frame's, which sizes type and lines.
PlotSpec nu_x_spec(const FrameState& s, double offset, bool comoving, int frame_height);

struct OverlayOptions {
  std::vector<Panel> panels;
  double length = 1, width = 1;  // the channel, for nu and the profiles' axis
  std::string velocity_unit = "\u221a(g d)";
  std::string temperature_unit = "g d";
};

class OverlayPainter : public FrameOverlay {
 public:
  // Opens the font; throws FontError naming its path.
  explicit OverlayPainter(OverlayOptions options,
                          const std::filesystem::path& font = kDefaultFontPath);
  ~OverlayPainter() override;

  // The window the next frame's panels show (not owned; must outlive the draw).
  void set_window(const WindowStats* stats) { stats_ = stats; }
  // The frame the next nu_x panels show, x measured from offset (not owned; must outlive the
  // draw).
  void set_frame(const FrameState* state, double offset, bool comoving) {
    frame_ = state, offset_ = offset, comoving_ = comoving;
  }
  // The panels' viewports in the last frame.
  const std::vector<Viewport>& viewports() const { return viewports_; }

  void draw(Image& image, const FrameLayout& layout) override;

 private:
  PlotFont font_;
  OverlayOptions options_;
  const WindowStats* stats_ = nullptr;
  const FrameState* frame_ = nullptr;
  double offset_ = 0;
  bool comoving_ = false;
  std::vector<Viewport> viewports_;
};

}  // namespace gpf::render
