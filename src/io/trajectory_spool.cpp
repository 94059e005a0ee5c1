#include "io/trajectory_spool.hpp"

#include <unistd.h>

#include <fstream>
#include <stdexcept>
#include <string>

namespace gpf {

TrajectorySpool::TrajectorySpool(std::filesystem::path path, std::size_t particles)
    : path_(std::move(path)), particles_(particles) {
  file_ = std::fopen(path_.c_str(), "wb");
  if (!file_) throw std::runtime_error("cannot write " + path_.string());
}

TrajectorySpool::TrajectorySpool(std::filesystem::path path, std::size_t particles,
                                 std::uint64_t keep_bytes)
    : path_(std::move(path)), particles_(particles), bytes_(keep_bytes) {
  std::error_code ec;
  std::filesystem::resize_file(path_, keep_bytes, ec);
  if (ec)
    throw std::runtime_error("cannot resume the trajectory " + path_.string() + ": " +
                             ec.message());
  file_ = std::fopen(path_.c_str(), "ab");
  if (!file_) throw std::runtime_error("cannot write " + path_.string());
}

TrajectorySpool::~TrajectorySpool() {
  if (file_) std::fclose(file_);
}

void TrajectorySpool::append(std::int64_t step, const Snapshot& frame) {
  const std::size_t n = frame.x.size();
  bool ok = std::fwrite(&step, sizeof step, 1, file_) == 1 &&
            std::fwrite(&frame.time, sizeof(double), 1, file_) == 1;
  for (const auto* v : {&frame.x, &frame.y, &frame.vx, &frame.vy})
    ok = ok && std::fwrite(v->data(), sizeof(double), n, file_) == n;
  if (!ok) throw std::runtime_error("cannot write " + path_.string());
  bytes_ += sizeof step + sizeof(double) * (1 + 4 * n);
}

void TrajectorySpool::sync() {
  if (std::fflush(file_) != 0 || ::fsync(fileno(file_)) != 0)
    throw std::runtime_error("cannot write " + path_.string());
}

void TrajectorySpool::read(std::uint64_t frames, double length, double width,
                           const std::function<void(std::int64_t, const Snapshot&)>& f) {
  std::fflush(file_);
  std::ifstream in(path_, std::ios::binary);
  Snapshot frame;
  frame.length = length;
  frame.width = width;
  for (auto* v : {&frame.x, &frame.y, &frame.vx, &frame.vy}) v->resize(particles_);
  for (std::uint64_t k = 0; k < frames; ++k) {
    std::int64_t step = 0;
    in.read(reinterpret_cast<char*>(&step), sizeof step);
    in.read(reinterpret_cast<char*>(&frame.time), sizeof(double));
    for (auto* v : {&frame.x, &frame.y, &frame.vx, &frame.vy})
      in.read(reinterpret_cast<char*>(v->data()), std::streamsize(particles_ * sizeof(double)));
    if (!in)
      throw std::runtime_error(path_.string() + ": trajectory frame " + std::to_string(k) +
                               " is missing");
    f(step, frame);
  }
}

void TrajectorySpool::remove() {
  if (file_) std::fclose(file_);
  file_ = nullptr;
  std::error_code ec;
  std::filesystem::remove(path_, ec);
}

}  // namespace gpf
