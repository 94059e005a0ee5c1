#pragma once
// One complete frame of a run: the part of the channel a camera shows (camera.hpp) with its disks
// coloured by a field, optional bin lines and numbers, a colour bar with the field's name, unit
// and tick values, and a caption line at the top; optionally a column at the right left free
// for overlay panels (overlay.hpp). Takes only a FrameState (positions and velocities), never
// the engine.
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "render/frame/camera.hpp"
#include "render/frame/colorbar.hpp"
#include "render/frame/colormap.hpp"
#include "render/frame/fields.hpp"
#include "render/frame/frame_options.hpp"
#include "render/frame/image.hpp"
#include "render/frame/text.hpp"
#include "render/gl/disk_pass.hpp"
#include "render/gl/gl_context.hpp"

namespace gpf::render {

// Where the parts of the last frame went, in image pixels (top-left origin).
struct FrameLayout {
  int width = 0, height = 0;  // the frame
  Viewport caption;           // the band of the caption line
  Viewport channel;           // the bounding box of the channel's strips
  // The camera's view is drawn in strips (one unless it is long): strip i shows x in
  // [x0 + i w / k, x0 + (i + 1) w / k] (w = x1 - x0 of the view), top to bottom, with its own
  // world -> pixel mapping. For the whole channel x0 = the co-moving offset (0 without).
  std::vector<Viewport> strips;
  std::vector<Mapping> strip_mappings;
  Viewport bar;        // the colour bar's gradient, exactly
  Viewport bar_title;  // the colour bar's title text
  int caption_px = 0;  // caption font size
  Mapping mapping;     // world -> pixels of the first strip
  WorldRect view;      // the world rectangle shown (all strips together)
  Viewport side;       // the column kept for panels (width 0 without one)
  Viewport content;    // where the channel may go: the frame less caption, bar and side
};

inline constexpr Rgba8 kFrameBackground{24, 24, 28, 255};

// Something drawn over a frame, like the overlay panels: into the frame's image after it is read
// back and the bin lines are drawn, before the caption and the colour bar.
class FrameOverlay {
 public:
  virtual ~FrameOverlay() = default;
  virtual void draw(Image& image, const FrameLayout& layout) = 0;
};

class FrameRenderer {
 public:
  // Opens the font and the GL context; throws FontError naming the font's path, GlError naming
  // the backend, std::invalid_argument for a bad colour map name.
  explicit FrameRenderer(const FrameOptions& options);
  ~FrameRenderer();
  FrameRenderer(const FrameRenderer&) = delete;
  FrameRenderer& operator=(const FrameRenderer&) = delete;

  // Draws one frame with the camera moved by x_offset along x (the co-moving offset; 0 for a
  // fixed camera); the returned image stays valid until the next call, and overlays may draw
  // into it. The first frame fixes the colour range when it is automatic.
  Image& render(const FrameState& state, std::string_view caption, double x_offset = 0,
                FrameOverlay* overlay = nullptr);

  const FrameLayout& layout() const { return layout_; }
  const Colormap& colormap() const { return *map_; }
  // The colour bar's title: the field's label and unit.
  std::string bar_title() const;
  Font& font() { return font_; }
  const GlContext& context() const { return *context_; }
  GlContext& context() { return *context_; }
  const FrameOptions& options() const { return options_; }

  // The colour range; fixed by the first frame (or by the options) and then never changed.
  bool range_fixed() const { return range_fixed_; }
  double range_lo() const { return lo_; }
  double range_hi() const { return hi_; }
  // Restores a range fixed earlier (a resumed run keeps the colours of its first frame).
  void fix_range(double lo, double hi);

 private:
  FrameOptions options_;
  Font font_;
  std::unique_ptr<GlContext> context_;
  std::unique_ptr<DiskPass> pass_;
  const Colormap* map_ = nullptr;
  bool range_fixed_ = false;
  double lo_ = 0, hi_ = 1;
  void draw_bins(const FrameState& s);
  FrameLayout layout_;
  Image image_;
  std::vector<double> values_;
  std::vector<Rgba8> colours_;
};

// The automatic range of a field's values: 2 % and 98 % percentiles, or [-p, p] with p the 98 %
// percentile of |value| for signed fields; widened when all values are (nearly) equal.
void robust_range(const std::vector<double>& values, bool symmetric, double& lo, double& hi);

// "t = 123.4 √(d/g)    1.2e4 collisions per particle    e_n = 0.9    ν = 0.56    β_w = 0.9";
// a NaN beta_w (no walls) is left out.
std::string frame_caption(double time, std::string_view time_unit, double collisions_per_particle,
                          double e_n, double nu, double beta_w);

}  // namespace gpf::render
