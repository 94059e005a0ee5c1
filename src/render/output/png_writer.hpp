#pragma once
// PNG frames with libpng, tuned for speed: zlib level 1 and no (or the SUB) row filter make a
// 1080p frame take tens of milliseconds instead of libpng's default 50-160 ms, for files
// somewhat larger than the smallest possible. Frames are written to a temporary name and
// renamed, so a reader (or a movie encoder watching the directory) never sees half a frame.
#include <filesystem>

#include "render/frame/image.hpp"

namespace gpf::render {

struct PngOptions {
  bool alpha = false;       // false: RGB, the alpha channel dropped (frames are opaque)
  int compression = 1;      // zlib level 0..9
  bool sub_filter = false;  // SUB filter (smaller for gradients, a little slower) or NONE
};

// Throws std::runtime_error naming path if the file cannot be written; no temporary is left.
void write_png(const std::filesystem::path& path, const Image& image,
               const PngOptions& options = {});

// Reads any 8-bit PNG (grey, RGB, with or without alpha) into RGBA8; for tests and reference
// images. Throws std::runtime_error naming path.
Image read_png(const std::filesystem::path& path);

}  // namespace gpf::render
