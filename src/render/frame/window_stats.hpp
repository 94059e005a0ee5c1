#pragma once
// Statistics over a sliding window of the most recent frames, for the live overlay panels:
// profiles U_x, T and nu across the channel, and P(u_x / sigma), P(u_y / sigma) of chosen bins.
// Fed with the same snapshots (positions, velocities) the frames are drawn from, never with the
// engine's internals; u is the fluctuation about the instantaneous mean of the disk's bin, as in
// the paper and in the frames' colours. Deterministic: the same frames give the same numbers.
#include <cstddef>
#include <deque>
#include <vector>

#include "render/frame/fields.hpp"

namespace gpf::render {

struct WindowOptions {
  int bins = 18;              // strips across the width
  int frames = 50;            // window length, frames
  std::vector<int> pdf_bins;  // bins (1-based) whose velocities are kept for P(u / sigma)
};

// P(u / sigma) of one bin and component: density estimated in hist_bins equal bins over
// [-max, max] and divided by its value at u = 0 (the central bin), so that P(0) = 1 as in the
// paper's figures; sigma = sqrt(<u^2>) over the window.
struct Pdf {
  std::vector<double> edges;  // hist_bins + 1
  std::vector<double> p;      // hist_bins; 0 where empty
  double sigma = 0;
  std::size_t samples = 0;
};

class WindowStats {
 public:
  explicit WindowStats(WindowOptions options);

  // Adds the frame; the oldest drops out once the window is full.
  void add(const FrameState& s);
  std::size_t frames() const { return window_.size(); }
  const WindowOptions& options() const { return options_; }

  // Per bin, over the window; NaN where a bin held no disk.
  std::vector<double> y_centres(double width) const;  // bin centres, d
  std::vector<double> Ux() const;
  std::vector<double> T() const;                              // (<u_x^2> + <u_y^2>) / 2
  std::vector<double> nu(double length, double width) const;  // (disks in bin) pi/4 / (L h)
  // component 0: u_x, 1: u_y; bin must be one of options().pdf_bins (else an empty Pdf).
  Pdf pdf(int bin, int component, int hist_bins = 41, double max = 5) const;

  // The window as plain numbers, for checkpoints; restore() throws std::invalid_argument for a
  // list that is not one save() wrote with the same options.
  std::vector<double> save() const;
  void restore(const std::vector<double>& data);

 private:
  struct Frame {
    std::vector<double> n, cx, ux2, uy2;      // per bin
    std::vector<std::vector<double>> ux, uy;  // per pdf bin, the disks' values
  };
  WindowOptions options_;
  std::deque<Frame> window_;
};

}  // namespace gpf::render
