#pragma once
// The statistics' bins across the channel: strips of height W / bins along y, numbered from 0
// at y = 0 (1-based in scenes and files). docs/model.md#bins.
#include <algorithm>
#include <cmath>

namespace gpf {

// The bin of a centre at height y; centres outside [0, W) fall into the edge bins.
inline int bin_index(double y, double width, int bins) {
  return std::clamp(static_cast<int>(std::floor(y / width * bins)), 0, bins - 1);
}

}  // namespace gpf
