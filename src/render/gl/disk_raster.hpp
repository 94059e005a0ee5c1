#pragma once
// The disk pass's CPU path: blends many small disks into an RGBA8 pixel block with the same
// coverage and blending as disk.frag under GL's (SRC_ALPHA, ONE_MINUS_SRC_ALPHA; ONE,
// ONE_MINUS_SRC_ALPHA) blend on an RGBA8 framebuffer. On llvmpipe every primitive costs about
// 0.5 us however small, so 1e5 disks of a few pixels are faster drawn here than as points.
#include <cstdint>
#include <span>
#include <vector>

#include "render/frame/image.hpp"

namespace gpf::render {

// A disk in framebuffer pixels (GL's y upwards), centre and radius as the vertex shaders compute
// them (float), so that the distances match gl_FragCoord's.
struct RasterDisk {
  float cx, cy, r;
  Rgba8 colour;
};

// A block of the framebuffer held in memory: width x height RGBA8 pixels, GL's row order (row 0
// at the bottom), its pixel (i, j) being framebuffer pixel (x + i, y + j).
struct PixelBlock {
  std::uint8_t* rgba = nullptr;
  int x = 0, y = 0, width = 0, height = 0;
};

// Blends disks, in order, over block. With threads = 2 the block is cut into two bands of rows,
// each drawn by its own thread over all disks clipped to the band, so every pixel sees the same
// disks in the same order as with one thread: the result does not depend on threads.
void raster_disks(std::span<const RasterDisk> disks, const PixelBlock& block, int threads = 2);

// Working memory kept from frame to frame: fresh pages cost a fault each (tens of us in a VM).
struct RasterScratch {
  std::vector<std::uint32_t> start, fill;
  std::vector<RasterDisk> binned;
};
// simd = false draws every pixel with the scalar loop (the reference the tests hold the
// vectorised loop to; it gives the same bytes).
void raster_disks(std::span<const RasterDisk> disks, const PixelBlock& block, int threads,
                  RasterScratch& scratch, bool simd = true);

}  // namespace gpf::render
