#include "io/trajectory_spool.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "io/atomic_file.hpp"

namespace gpf {
namespace {

bool read_all(int fd, char* data, std::size_t n, std::uint64_t offset) {
  while (n > 0) {
    const ssize_t r = ::pread(fd, data, n, off_t(offset));
    if (r < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    if (r == 0) {
      errno = 0;
      return false;
    }
    data += r, n -= std::size_t(r), offset += std::uint64_t(r);
  }
  return true;
}

}  // namespace

std::uint64_t TrajectorySpool::hash_bytes(std::uint64_t h, const void* data, std::size_t bytes) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t k = 0; k + 8 <= bytes; k += 8) {
    std::uint64_t w;
    std::memcpy(&w, p + k, 8);
    h ^= w * 0x9e3779b97f4a7c15ULL;
    h = ((h << 31) | (h >> 33)) * 0xc2b2ae3d27d4eb4fULL;
  }
  return h;
}

void TrajectorySpool::fail(const std::string& what, int err) const {
  throw std::runtime_error("cannot " + what + " " + path_.string() +
                           (err ? std::string(": ") + std::strerror(err) : std::string()));
}

TrajectorySpool::TrajectorySpool(std::filesystem::path path, std::size_t particles)
    : path_(std::move(path)), particles_(particles) {
  fd_ = open_no_follow(path_, O_RDWR | O_CREAT | O_TRUNC);
}

TrajectorySpool::TrajectorySpool(std::filesystem::path path, std::size_t particles,
                                 std::uint64_t keep_bytes, std::uint64_t hash)
    : path_(std::move(path)), particles_(particles), bytes_(keep_bytes) {
  fd_ = open_no_follow(path_, keep_bytes == 0 ? O_RDWR | O_CREAT : O_RDWR);
  struct stat st;
  if (::fstat(fd_, &st) != 0) fail("resume the trajectory", errno);
  const std::string cannot = "cannot resume the trajectory " + path_.string() + ": ";
  if (!S_ISREG(st.st_mode)) throw std::runtime_error(cannot + "not a regular file");
  if (std::uint64_t(st.st_size) < keep_bytes)
    throw std::runtime_error(cannot + "it holds " + std::to_string(st.st_size) +
                             " bytes, the checkpoint counts " + std::to_string(keep_bytes) +
                             " (it was cut short or replaced since); the run cannot be resumed");
  std::vector<char> block(std::size_t(8) << 20);
  std::uint64_t h = kHashSeed;
  for (std::uint64_t at = 0; at < keep_bytes;) {
    const std::size_t n = std::size_t(std::min<std::uint64_t>(block.size(), keep_bytes - at));
    if (!read_all(fd_, block.data(), n, at)) fail("read", errno);
    h = hash_bytes(h, block.data(), n);
    at += n;
  }
  if (h != hash)
    throw std::runtime_error(cannot + "its first " + std::to_string(keep_bytes) +
                             " bytes are not those the checkpoint counted (written by another "
                             "run since?); the run cannot be resumed");
  hash_ = h;
  // The frames after the checkpoint are drawn again.
  if (::ftruncate(fd_, off_t(keep_bytes)) != 0) fail("resume the trajectory", errno);
}

TrajectorySpool::~TrajectorySpool() {
  if (fd_ >= 0) ::close(fd_);
}

void TrajectorySpool::append(std::int64_t step, const Snapshot& frame,
                             std::span<const std::int32_t> image_x,
                             std::span<const std::int32_t> image_y) {
  const std::size_t n = particles_;
  if (frame.x.size() != n || frame.y.size() != n || frame.vx.size() != n || frame.vy.size() != n ||
      image_x.size() != n || image_y.size() != n)
    throw std::invalid_argument("TrajectorySpool::append: a frame of " + std::to_string(n) +
                                " disks needs " + std::to_string(n) +
                                " positions, velocities and image counts");
  // 2 n int32 image counts fill n doubles: the frame stays a whole number of 8-byte words,
  // which the hash reads.
  std::vector<double>& buffer = buffer_;
  buffer.resize(2 + 5 * n);
  std::memcpy(buffer.data(), &step, sizeof step);
  buffer[1] = frame.time;
  double* out = buffer.data() + 2;
  for (const auto* v : {&frame.x, &frame.y, &frame.vx, &frame.vy}) {
    std::memcpy(out, v->data(), n * sizeof(double));
    out += n;
  }
  auto* images = reinterpret_cast<char*>(out);
  std::memcpy(images, image_x.data(), n * sizeof(std::int32_t));
  std::memcpy(images + n * sizeof(std::int32_t), image_y.data(), n * sizeof(std::int32_t));
  const std::size_t bytes = buffer.size() * sizeof(double);
  if (!write_all_at(fd_, reinterpret_cast<const char*>(buffer.data()), bytes, bytes_)) {
    const int err = errno;
    // Whatever part of the frame reached the file is cut off again: the file ends at a frame.
    if (::ftruncate(fd_, off_t(bytes_)) != 0) {
    }
    fail("write", err);
  }
  hash_ = hash_bytes(hash_, buffer.data(), bytes);
  bytes_ += bytes;
}

void TrajectorySpool::sync() {
  if (::fsync(fd_) != 0) fail("write", errno);
}

void TrajectorySpool::read(std::uint64_t frames, double length, double width,
                           const FrameReader& f) {
  Snapshot frame;
  frame.length = length;
  frame.width = width;
  for (auto* v : {&frame.x, &frame.y, &frame.vx, &frame.vy}) v->resize(particles_);
  std::vector<std::int32_t> image_x(particles_), image_y(particles_);
  const std::size_t n = particles_ * sizeof(double);
  const std::size_t m = particles_ * sizeof(std::int32_t);
  std::uint64_t at = 0;
  for (std::uint64_t k = 0; k < frames; ++k) {
    std::int64_t step = 0;
    bool ok = read_all(fd_, reinterpret_cast<char*>(&step), sizeof step, at) &&
              read_all(fd_, reinterpret_cast<char*>(&frame.time), sizeof(double), at + 8);
    at += 16;
    for (auto* v : {&frame.x, &frame.y, &frame.vx, &frame.vy}) {
      ok = ok && read_all(fd_, reinterpret_cast<char*>(v->data()), n, at);
      at += n;
    }
    for (auto* v : {&image_x, &image_y}) {
      ok = ok && read_all(fd_, reinterpret_cast<char*>(v->data()), m, at);
      at += m;
    }
    if (!ok)
      throw std::runtime_error(path_.string() + ": trajectory frame " + std::to_string(k) +
                               " is missing");
    f(step, frame, image_x, image_y);
  }
}

void TrajectorySpool::remove() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  ::unlink(path_.c_str());
}

}  // namespace gpf
