#pragma once
// A space-time diagram of the local area fraction: one row per frame, x cut into columns, the
// area fraction of a band of bins in each column; drawn as an image of its own with x across,
// time upwards, viridis colours and a colour bar. A density wave shows as a stripe whose slope
// is its speed (upright in a co-moving frame that moves with it).
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "render/frame/colormap.hpp"
#include "render/frame/fields.hpp"
#include "render/frame/image.hpp"
#include "render/frame/text.hpp"

namespace gpf::render {

struct SpacetimeOptions {
  int bins = 18;                // strips across the width (stats.bins)
  int bin_lo = 1, bin_hi = 18;  // the band: bins bin_lo ... bin_hi (1 at y = 0), inclusive
  int columns = 64;             // x columns across the channel
};

// The area fraction of each of `columns` equal columns of x (x measured from x_offset,
// periodically) in the band y0 <= y < y1, counting the disks whose centre lies in the band, each
// with the exact part of its area (radius 0.5) that falls into each column: a disk across a column
// boundary is shared, so the values have no aliasing from where the boundaries fall.
std::vector<double> band_area_fraction(const FrameState& s, double y0, double y1, int columns,
                                       double x_offset);

class SpacetimeDiagram {
 public:
  // Throws std::invalid_argument for a band outside 1 ... bins or fewer than 1 column.
  SpacetimeDiagram(const SpacetimeOptions& options, double length, double width);

  // Appends the row of a frame at s.time, x measured from x_offset (the co-moving offset).
  void add(const FrameState& s, double x_offset = 0);

  int columns() const { return options_.columns; }
  std::size_t rows() const { return times_.size(); }
  double value(std::size_t row, int column) const {
    return values_[row * static_cast<std::size_t>(options_.columns) + column];
  }
  const std::vector<double>& times() const { return times_; }
  const std::vector<double>& values() const { return values_; }
  // Restores rows saved earlier (a resumed run continues its diagram); throws
  // std::invalid_argument if the sizes do not match.
  void restore(std::vector<double> times, std::vector<double> values);

  // A colour range for the values so far: their 1st and 99th percentiles (a few hot or empty
  // cells do not wash out the waves), widened to at least 0.02 around their middle.
  std::pair<double, double> auto_range() const;

  struct Style {
    int width = 1200, height = 900;  // of the image
    std::string time_unit = "\u221a(d/g)";
    bool comoving = false;              // x axis labelled x - X(t)
    double lo = 0, hi = kClosePacking;  // colour range
  };
  // The diagram as an image: title, axes with ticks, the rows (averaged where several fall on
  // one pixel), a colour bar. Needs at least one row (else an image with the title only).
  Image draw(Font& font, const Colormap& map, const Style& style) const;

  // Where draw() put the data, for tests: pixel rectangle (top-left origin).
  struct Plot {
    int x = 0, y = 0, width = 0, height = 0;
  };
  static Plot plot_rect(const Style& style);

 private:
  SpacetimeOptions options_;
  double length_, width_;
  std::vector<double> times_, values_;
};

}  // namespace gpf::render
