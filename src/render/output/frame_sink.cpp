#include "render/output/frame_sink.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <stdexcept>
#include <vector>

#include "render/output/movie_concat.hpp"
#include "render/output/png_writer.hpp"

namespace gpf::render {

namespace fs = std::filesystem;

namespace {

struct Part {
  std::uint64_t first = 0, end = 0;
  fs::path path;
};

// part_<first>_<end>.mp4 with six or more digits each; anything else is not a finished part.
bool parse_part(const fs::path& path, Part& part) {
  unsigned long long first = 0, end = 0;
  char tail = 0;
  const std::string name = path.filename().string();
  if (std::sscanf(name.c_str(), "part_%llu_%llu.mp%c", &first, &end, &tail) != 3 || tail != '4' ||
      name != FrameSink::part_name(first, end) || !(end > first))
    return false;
  part = {first, end, path};
  return true;
}

// open_%06d.mp4, a part being written, or its temporary open_%06d.mp4.part.
bool is_open_part(const std::string& name) {
  unsigned long long first = 0;
  if (std::sscanf(name.c_str(), "open_%llu.mp4", &first) != 1) return false;
  const std::string open = fmt::format("open_{:06d}.mp4", first);
  return name == open || name == open + ".part";
}

std::vector<Part> finished_parts(const fs::path& dir) {
  std::vector<Part> parts;
  if (!fs::is_directory(dir)) return parts;
  for (const auto& entry : fs::directory_iterator(dir)) {
    Part p;
    if (parse_part(entry.path(), p)) parts.push_back(p);
  }
  std::sort(parts.begin(), parts.end(),
            [](const Part& a, const Part& b) { return a.first < b.first; });
  return parts;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

std::string FrameSink::part_name(std::uint64_t first, std::uint64_t end) {
  return fmt::format("part_{:06d}_{:06d}.mp4", first, end);
}

FrameSink::FrameSink(const FrameSinkOptions& options, std::uint64_t frames_done, bool resuming)
    : options_(options), next_(frames_done), session_first_(frames_done), part_first_(frames_done) {
  // A new run finds no frames, parts or movie of another run here: its folder's manifest
  // (io/run_folder.hpp) had them removed, or refused the folder, before the run began. The
  // folders are real ones, not links (the manifest's check); creating them follows none.
  for (const fs::path& d : {frames_dir(), parts_dir()})
    if (fs::is_symlink(d))
      throw std::runtime_error(fmt::format(
          "{} is a symbolic link; gpf does not write frames through links", d.string()));
  if (options_.png) {
    fs::create_directories(frames_dir());
    png_queue_ = std::make_unique<FrameQueue>(
        [dir = frames_dir()](const Image& image, std::uint64_t index) {
          write_png(dir / fmt::format("frame_{:06d}.png", index), image);
        },
        options_.queue_frames);
  }
  if (options_.movie) {
    fs::create_directories(parts_dir());
    if (resuming) {
      // Keep the parts that end at or before the checkpoint; the rest (and any unfinished
      // file) hold frames that will be drawn again.
      std::uint64_t covered = 0;
      for (const auto& entry : fs::directory_iterator(parts_dir())) {
        const std::string name = entry.path().filename().string();
        Part p;
        // Only names this sink writes: a part_of_my_holiday.mp4 or open_notes.mp4 is not one.
        if (parse_part(entry.path(), p) ? p.end > frames_done : is_open_part(name))
          fs::remove(entry.path());
      }
      for (const Part& p : finished_parts(parts_dir())) {
        if (p.first != covered) break;
        covered = p.end;
      }
      if (covered != frames_done) encode_from_png(covered, frames_done);
    }
    movie_queue_ = std::make_unique<FrameQueue>(
        [this](const Image& image, std::uint64_t) { writer_->add(image); }, options_.queue_frames);
  }
}

FrameSink::~FrameSink() {
  // Workers first (they use writer_); the open part is then abandoned: MovieWriter removes its
  // temporary file, and a resumed run draws those frames again.
  png_queue_.reset();
  movie_queue_.reset();
}

void FrameSink::encode_from_png(std::uint64_t first, std::uint64_t end) {
  // Parts are missing (removed by hand, say): frames first .. end-1 are encoded again from
  // their PNG files, into one part that replaces whatever parts start at or after first.
  const auto png = [&](std::uint64_t k) {
    return frames_dir() / fmt::format("frame_{:06d}.png", k);
  };
  for (std::uint64_t k = first; k < end; ++k)
    if (!fs::exists(png(k)))
      throw std::runtime_error(fmt::format(
          "{}: the movie's parts hold frames 0 .. {} of the {} drawn before the checkpoint, and "
          "{} is missing to encode the rest again; the movie cannot be completed (start the run "
          "again)",
          parts_dir().string(), first, end, png(k).string()));
  for (const Part& p : finished_parts(parts_dir()))
    if (p.first >= first) fs::remove(p.path);
  const fs::path open = parts_dir() / fmt::format("open_{:06d}.mp4", first);
  Image image = read_png(png(first));
  MovieWriter movie(open, image.width, image.height, options_.fps, options_.movie_options);
  for (std::uint64_t k = first; k < end; ++k) {
    if (k > first) image = read_png(png(k));
    movie.add(image);
  }
  movie.close();
  fs::rename(open, parts_dir() / part_name(first, end));
}

void FrameSink::open_part(const Image& first_frame) {
  // Written as open_<first>.mp4 and renamed to its final name by close_part(), which knows the
  // end: a part named part_A_B.mp4 is always complete.
  writer_ = std::make_unique<MovieWriter>(parts_dir() / fmt::format("open_{:06d}.mp4", part_first_),
                                          first_frame.width, first_frame.height, options_.fps,
                                          options_.movie_options);
}

void FrameSink::close_part() {
  if (!writer_) return;
  writer_->close();
  const fs::path open = parts_dir() / fmt::format("open_{:06d}.mp4", part_first_);
  const fs::path done = parts_dir() / part_name(part_first_, next_);
  std::error_code ec;
  fs::rename(open, done, ec);
  if (ec)
    throw std::runtime_error(
        fmt::format("{}: cannot rename to {}: {}", open.string(), done.string(), ec.message()));
  writer_.reset();
  part_first_ = next_;
}

void FrameSink::add(const Image& image, std::uint64_t index) {
  if (index != next_)
    throw std::logic_error(fmt::format("frame {} added, {} expected", index, next_));
  if (png_queue_) png_queue_->push(image, index);
  if (movie_queue_) {
    if (!writer_) open_part(image);  // the worker is idle: no frame of this part is queued yet
    movie_queue_->push(image, index);
  }
  ++next_;
}

void FrameSink::checkpoint() {
  if (png_queue_) png_queue_->drain();
  if (movie_queue_) {
    movie_queue_->drain();
    close_part();
  }
}

void FrameSink::finish() {
  checkpoint();
  if (!movie_queue_) return;
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<fs::path> paths;
  for (const Part& p : finished_parts(parts_dir())) paths.push_back(p.path);
  if (paths.empty()) return;
  report_.parts = int(paths.size());
  report_.movie_frames = concatenate_movies(paths, movie_path(), options_.fps);
  // The parts (all of them this run's), then the folder if nothing else is in it.
  std::error_code ignored;
  for (const fs::path& p : paths) fs::remove(p, ignored);
  fs::remove(parts_dir(), ignored);
  report_.join_seconds = seconds_since(t0);
}

FrameSinkReport FrameSink::report() const {
  FrameSinkReport r = report_;
  r.frames = next_ - session_first_;
  if (png_queue_) r.png_seconds = png_queue_->busy_seconds();
  if (movie_queue_) r.encode_seconds = movie_queue_->busy_seconds();
  r.wait_seconds = (png_queue_ ? png_queue_->wait_seconds() : 0) +
                   (movie_queue_ ? movie_queue_->wait_seconds() : 0);
  return r;
}

}  // namespace gpf::render
