#pragma once
// MP4 movies from rendered frames, through libavcodec/libavformat (FFmpeg 5.1). The file is
// H.264 in yuv420p (what every player decodes) with the moov atom at the front (movflags
// +faststart), so a browser can start playing before the whole file has arrived. It is written
// to a temporary name next to the target and renamed by close(), so a half-written movie is
// never mistaken for a finished one.
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

#include "render/frame/image.hpp"

namespace gpf::render {

struct MovieError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct MovieOptions {
  int crf = 28;                      // x264 constant rate factor: 0 lossless .. 51 worst
  std::string preset = "superfast";  // x264 speed/size trade-off (docs/performance.md#movie-size)
  std::string codec = "libx264";     // tried first; see MovieWriter for the fallbacks
  // Encoder threads. Fixed, not "auto": x264's output depends on its thread count (it is
  // deterministic for a given count), so a movie must not change with the machine's cores.
  int threads = 2;
};

class MovieWriter {
 public:
  // A movie of width x height frames at fps frames per second. yuv420p needs even sizes, so an
  // odd width or height is rounded down (the last column or row is cropped, never rescaled) and
  // a note goes to stderr. If options.codec is not available, libx264, libopenh264 and mpeg4
  // are tried in turn and the one used is named on stderr (once per process). Throws
  // MovieError naming path and the libav error.
  MovieWriter(const std::filesystem::path& path, int width, int height, int fps,
              const MovieOptions& options = {});
  ~MovieWriter();  // without close(): the temporary file is removed, nothing is renamed
  MovieWriter(const MovieWriter&) = delete;
  MovieWriter& operator=(const MovieWriter&) = delete;

  // Appends one frame; it must be the width x height given to the constructor.
  void add(const Image& image);
  // Flushes the encoder, writes the trailer (and moves moov to the front), renames the file.
  void close();

  const std::string& codec_name() const;  // the encoder actually used, e.g. "libx264"
  int width() const;                      // as encoded (even)
  int height() const;
  long frames() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace gpf::render
