#pragma once
// PNG frames, tuned for speed: the SUB row filter, zlib level 1 with RLE matching, and bands
// of rows compressed on several threads into one zlib stream, so that a 1080p frame takes
// ~15 ms of CPU and about a sixth of the bytes of unfiltered rows. The bytes depend only on the
// image and the options, never on the threads. Frames are written to a temporary name and
// renamed, so a reader (or a movie encoder watching the directory) never sees half a frame.
#include <filesystem>

#include "render/frame/image.hpp"

namespace gpf::render {

struct PngOptions {
  bool alpha = false;      // false: RGB, the alpha channel dropped (frames are opaque)
  int compression = 1;     // zlib level 0..9
  bool sub_filter = true;  // SUB filter (runs of zeros where colours are flat) or NONE
  int threads = 0;         // 0: one per core, at most 8
};

// Throws std::runtime_error naming path if the file cannot be written; no temporary is left.
void write_png(const std::filesystem::path& path, const Image& image,
               const PngOptions& options = {});

// Reads any 8-bit PNG (grey, RGB, with or without alpha) into RGBA8; for tests and reference
// images. Throws std::runtime_error naming path.
Image read_png(const std::filesystem::path& path);

}  // namespace gpf::render
