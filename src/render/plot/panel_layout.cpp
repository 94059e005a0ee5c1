#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "render/plot/overlay.hpp"

namespace gpf::render {

double side_fraction(const std::vector<Panel>& panels) {
  for (const Panel& p : panels)
    if (p.at_auto) return kSideFraction;
  return 0;
}

std::vector<Viewport> place_panels(const std::vector<Panel>& panels, int width, int height,
                                   const Viewport& side) {
  std::vector<Viewport> out(panels.size());
  const int stacked = static_cast<int>(
      std::count_if(panels.begin(), panels.end(), [](const Panel& p) { return p.at_auto; }));
  const int gap = std::max(2, std::min(width, height) / 80);
  int slot_h = 0;
  if (stacked > 0)
    slot_h = std::min((side.height - (stacked - 1) * gap) / stacked, side.width * 3 / 4);
  // Stacked panels centred vertically in the column, so a few short ones do not hug the top.
  int y = side.y + std::max(0, (side.height - stacked * slot_h - (stacked - 1) * gap) / 2);
  for (std::size_t i = 0; i < panels.size(); ++i) {
    const Panel& p = panels[i];
    if (p.at_auto) {
      out[i] = {side.x, y, side.width, std::max(1, slot_h)};
      y += slot_h + gap;
    } else {
      const int x0 = static_cast<int>(std::lround(p.at[0] * width));
      const int y0 = static_cast<int>(std::lround(p.at[1] * height));
      out[i] = {x0, y0, std::max(1, static_cast<int>(std::lround(p.at[2] * width))),
                std::max(1, static_cast<int>(std::lround(p.at[3] * height)))};
    }
  }
  return out;
}

}  // namespace gpf::render
