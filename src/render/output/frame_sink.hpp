#pragma once
// Where a run's rendered frames go: PNG files DIR/frames/frame_%06d.png and/or the movie
// DIR/movie.mp4, each written by its own worker thread (FrameQueue) while the run goes on.
//
// The movie is encoded as the frames come, in parts DIR/movie-parts/part_<first>_<end>.mp4 that
// end at checkpoints (frames first .. end-1), and joined without re-encoding at the end. A
// resumed run keeps the parts that end at or before its checkpoint's frame count, removes the
// rest (frames drawn after the checkpoint are drawn again) and continues with a new part, so
// its movie holds every frame without needing the PNG files. (Missing parts are encoded again
// from the PNG files, if they are there.)
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "render/frame/image.hpp"
#include "render/output/frame_queue.hpp"
#include "render/output/movie_writer.hpp"

namespace gpf::render {

struct FrameSinkOptions {
  std::filesystem::path dir;  // the run's directory
  bool png = true;            // DIR/frames/frame_%06d.png
  bool movie = false;         // DIR/movie.mp4
  int fps = 30;
  MovieOptions movie_options;
  // Frames that may wait for each worker. A few smooth out frames that take longer; more only
  // cost memory (8 MB a 1080p frame).
  std::size_t queue_frames = 4;
};

// What the workers did, for the run's report.
struct FrameSinkReport {
  std::uint64_t frames = 0;   // frames of this session
  double png_seconds = 0;     // worker time writing PNG files
  double encode_seconds = 0;  // worker time converting to yuv420p and encoding
  double wait_seconds = 0;    // run's time waiting for a full queue (the workers were behind)
  double join_seconds = 0;    // joining the movie's parts at the end
  int parts = 0;              // movie parts joined
  long movie_frames = 0;
};

class FrameSink {
 public:
  // frames_done: frames drawn before (a resumed run's checkpoint count; 0 for a new run). A new
  // run (resuming false) removes nothing: the run's folder (io/run_folder.hpp) made sure that no
  // other run's frames, parts or movie are there. If a resumed run's movie parts do not cover
  // frames 0 .. frames_done-1, the rest is encoded again from the PNG files; throws
  // std::runtime_error naming the first missing one if they are not there either. Throws if
  // DIR/frames or DIR/movie-parts is a symbolic link.
  FrameSink(const FrameSinkOptions& options, std::uint64_t frames_done, bool resuming);
  ~FrameSink();  // without finish(): stops the workers; finished parts stay for a resume
  FrameSink(const FrameSink&) = delete;
  FrameSink& operator=(const FrameSink&) = delete;

  // Queues frame number index (which must be the next one) for the PNG and movie workers.
  void add(const Image& image, std::uint64_t index);
  // Waits until every frame so far is written and closes the open movie part: afterwards the
  // frames on disk are exactly those added. Call it before writing a checkpoint.
  void checkpoint();
  // checkpoint(), then joins the parts into DIR/movie.mp4 and removes them (and DIR/movie-parts
  // if nothing else is in it).
  void finish();

  std::uint64_t next_frame() const { return next_; }
  FrameSinkReport report() const;
  std::filesystem::path frames_dir() const { return options_.dir / "frames"; }
  std::filesystem::path movie_path() const { return options_.dir / "movie.mp4"; }
  std::filesystem::path parts_dir() const { return options_.dir / "movie-parts"; }
  static std::string part_name(std::uint64_t first, std::uint64_t end);

 private:
  void encode_from_png(std::uint64_t first, std::uint64_t end);
  void open_part(const Image& first_frame);
  void close_part();

  FrameSinkOptions options_;
  std::uint64_t next_ = 0, session_first_ = 0;
  std::uint64_t part_first_ = 0;
  std::unique_ptr<MovieWriter> writer_;  // the open part; used by the movie worker
  // Declared after writer_: destroyed first, so the worker has stopped before the writer goes.
  std::unique_ptr<FrameQueue> png_queue_, movie_queue_;
  FrameSinkReport report_;
};

}  // namespace gpf::render
