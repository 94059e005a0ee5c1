#include "run/frame_session.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

#include "common/units.hpp"
#include "render/frame/spacetime.hpp"
#include "render/frame/window_stats.hpp"
#include "render/output/png_writer.hpp"
#include "render/plot/overlay.hpp"

namespace gpf {

std::string frame_time_unit(const Scene& scene) {
  return unit_names(scene.engine.gravity > 0).time_display;
}

FrameSession::FrameSession(const Scene& scene)
    : scene_(scene), walls_(scene.engine.boundary_y == BoundaryY::walls) {
  const RenderSettings& r = scene.render;
  const bool gravity = scene.engine.gravity > 0;
  // The keys filled r.frame; what follows from the other sections is filled in here.
  render::FrameOptions o = r.frame;
  o.bins = scene.stats.bins;
  o.velocity_unit = unit_names(gravity).velocity_display;
  const std::vector<Panel>& panels = r.panels;
  o.side_fraction = render::side_fraction(panels);
  try {
    renderer_ = std::make_unique<render::FrameRenderer>(o);
    if (!panels.empty()) {
      render::OverlayOptions oo;
      oo.panels = panels;
      oo.length = scene.engine.length;
      oo.width = scene.engine.width;
      oo.velocity_unit = o.velocity_unit;
      oo.temperature_unit = unit_names(gravity).temperature_display;
      overlay_ = std::make_unique<render::OverlayPainter>(std::move(oo), o.font);
    }
  } catch (const render::GlError& e) {
    throw std::runtime_error(fmt::format(
        "[render] needs an OpenGL context for its frames (render.gl = \"{}\"; allowed: {}): {}",
        name_of(r.frame.backend), allowed_names<GlBackend>(), e.what()));
  } catch (const render::FontError& e) {
    throw std::runtime_error(fmt::format("[render] needs a font for its frames: {}", e.what()));
  }
  if (!panels.empty()) {
    render::WindowOptions wo;
    wo.bins = scene.stats.bins;
    wo.frames = r.window;
    for (const Panel& p : panels)
      for (int b : p.bins)
        if (std::find(wo.pdf_bins.begin(), wo.pdf_bins.end(), b) == wo.pdf_bins.end())
          wo.pdf_bins.push_back(b);
    window_ = std::make_unique<render::WindowStats>(wo);
  }
  if (r.spacetime) {
    render::SpacetimeOptions so;
    so.bins = scene.stats.bins;
    so.bin_lo = r.spacetime_bins.lo;
    so.bin_hi = r.spacetime_bins.hi;
    // About one column per d: finer than a disk resolves nothing a density wave shows.
    so.columns = r.spacetime_columns > 0
                     ? r.spacetime_columns
                     : std::clamp(static_cast<int>(std::lround(scene.engine.length)), 2, 4096);
    spacetime_ =
        std::make_unique<render::SpacetimeDiagram>(so, scene.engine.length, scene.engine.width);
  }
}

FrameSession::~FrameSession() = default;

render::FrameState FrameSession::state_of(const Snapshot& snap) const {
  return {snap.time, snap.length, snap.width, walls_, snap.x, snap.y, snap.vx, snap.vy};
}

const render::Image& FrameSession::draw(const Snapshot& snap, double cpp) {
  const RenderSettings& r = scene_.render;
  const render::FrameState state = state_of(snap);
  double offset = 0;
  if (r.comoving && r.comoving_velocity) {
    offset = render::constant_velocity_offset(*r.comoving_velocity, snap.time, snap.length);
    comoving_ = {offset, snap.time, *r.comoving_velocity, true};  // offset() reports it
  } else if (r.comoving) {
    const double mean = render::band_mean_velocity(snap.y, snap.vx, snap.width, scene_.stats.bins,
                                                   r.comoving_bins.lo, r.comoving_bins.hi);
    offset = comoving_.advance(snap.time, mean, snap.length);
  }
  if (window_) window_->add(state);
  if (spacetime_) spacetime_->add(state, offset);
  if (overlay_) {
    overlay_->set_window(window_.get());
    overlay_->set_frame(&state, offset, r.comoving);
  }
  const std::string caption = render::frame_caption(
      snap.time, frame_time_unit(scene_), cpp, scene_.engine.e_n, scene_.area_fraction,
      walls_ ? scene_.engine.beta_w : std::numeric_limits<double>::quiet_NaN());
  return renderer_->render(state, caption, offset, overlay_.get());
}

void FrameSession::write_spacetime(const std::filesystem::path& path) const {
  if (!spacetime_ || spacetime_->rows() == 0) return;
  render::SpacetimeDiagram::Style st;
  st.width = scene_.render.frame.width;
  st.height = scene_.render.frame.height;
  st.time_unit = frame_time_unit(scene_);
  st.comoving = scene_.render.comoving;
  if (scene_.render.spacetime_range_auto)
    std::tie(st.lo, st.hi) = spacetime_->auto_range();
  else
    st.lo = scene_.render.spacetime_range_lo, st.hi = scene_.render.spacetime_range_hi;
  const render::Image image = spacetime_->draw(renderer_->font(), render::Colormap::viridis(), st);
  render::write_png(path, image);
}

void FrameSession::save(ArchiveWriter& w) const {
  w.tag("GPFFRAME");
  w.put(comoving_);
  w.put(window_ ? window_->save() : std::vector<double>{});
  w.put(spacetime_ ? spacetime_->times() : std::vector<double>{});
  w.put(spacetime_ ? spacetime_->values() : std::vector<double>{});
}

void FrameSession::load(ArchiveReader& r) {
  r.expect("GPFFRAME");
  r.get(comoving_);
  std::vector<double> window, times, values;
  r.get(window);
  r.get(times);
  r.get(values);
  try {
    if (window_) window_->restore(window);
    if (spacetime_) spacetime_->restore(std::move(times), std::move(values));
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(std::string("checkpoint: ") + e.what());
  }
}

}  // namespace gpf
