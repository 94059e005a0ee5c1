#pragma once
// Everything [render] draws for one run, shared by `gpf run` (frames while simulating) and
// `gpf render` (frames from a stored trajectory): the frame renderer with its camera, the
// co-moving offset, the sliding window behind the overlay panels and the space-time diagram.
// Fed with snapshots only, one per frame, in time order.
#include <filesystem>
#include <memory>
#include <string>

#include "engine/archive.hpp"
#include "engine/snapshot.hpp"
#include "render/frame/camera.hpp"
#include "render/frame/frame_renderer.hpp"
#include "scene/scene.hpp"

namespace gpf {

namespace render {
class SpacetimeDiagram;
class WindowStats;
class OverlayPainter;
}  // namespace render

class FrameSession {
 public:
  // Opens the font and the GL context for scene's [render]; throws std::runtime_error with one
  // line naming render.gl and the backend, or the font's path.
  explicit FrameSession(const Scene& scene);
  ~FrameSession();
  FrameSession(const FrameSession&) = delete;
  FrameSession& operator=(const FrameSession&) = delete;

  // Draws the frame of snap; cpp (collisions per particle) goes into the caption. The image
  // stays valid until the next call.
  const render::Image& draw(const Snapshot& snap, double cpp);

  render::FrameRenderer& renderer() { return *renderer_; }
  double offset() const { return comoving_.offset; }

  // DIR/spacetime.png: whether the scene asks for it, and writing it (atomically) from the rows
  // so far; write_spacetime does nothing without it or before the first frame.
  bool has_spacetime() const { return spacetime_ != nullptr; }
  void write_spacetime(const std::filesystem::path& path) const;
  const render::SpacetimeDiagram* spacetime() const { return spacetime_.get(); }

  // The state that later frames depend on (offset, window, space-time rows), for checkpoints.
  void save(ArchiveWriter& w) const;
  void load(ArchiveReader& r);

 private:
  render::FrameState state_of(const Snapshot& snap) const;
  Scene scene_;
  bool walls_;
  std::unique_ptr<render::FrameRenderer> renderer_;
  render::ComovingOffset comoving_;
  std::unique_ptr<render::WindowStats> window_;
  std::unique_ptr<render::SpacetimeDiagram> spacetime_;
  std::unique_ptr<render::OverlayPainter> overlay_;
};

// The caption's time unit: sqrt(d/g), or d/sqrt(T0) without gravity.
std::string frame_time_unit(const Scene& scene);

}  // namespace gpf
