#pragma once
// Trajectory frames as the run makes them, appended to one file and synced at each checkpoint,
// then copied into run.h5 when the run ends: run.h5 is written once, whole, and a killed run
// resumes with the frames up to its checkpoint. The spool keeps a running hash of its bytes,
// which the checkpoint stores: a resumed run accepts the file only if its first bytes are
// exactly those the checkpoint counted, never a shorter, padded or foreign one.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "engine/snapshot.hpp"

namespace gpf {

class TrajectorySpool {
 public:
  // A new spool (truncates). Never follows a symbolic link. Throws std::runtime_error naming the
  // file.
  TrajectorySpool(std::filesystem::path path, std::size_t particles);
  // An existing one, for a resumed run: keeps its first keep_bytes (the frames after the
  // checkpoint are redone), which must hash to hash (the checkpoint's hash()); throws
  // std::runtime_error naming the file if it is shorter or its bytes differ.
  TrajectorySpool(std::filesystem::path path, std::size_t particles, std::uint64_t keep_bytes,
                  std::uint64_t hash);
  ~TrajectorySpool();
  TrajectorySpool(const TrajectorySpool&) = delete;
  TrajectorySpool& operator=(const TrajectorySpool&) = delete;

  // Appends one frame: its step (collisions so far), time, positions and velocities, and each
  // disk's count of crossings of the periodic edges along x and y (Simulation::images), which
  // unwrap the positions. std::invalid_argument if the arrays are not all of particles disks.
  void append(std::int64_t step, const Snapshot& frame, std::span<const std::int32_t> image_x,
              std::span<const std::int32_t> image_y);
  // Syncs: the bytes counted so far are on disk.
  void sync();
  std::uint64_t bytes() const { return bytes_; }
  // The hash of the bytes so far.
  std::uint64_t hash() const { return hash_; }

  // Calls f(step, frame, image_x, image_y) for each of the first `frames` frames; frame carries
  // length and width.
  using FrameReader = std::function<void(
      std::int64_t, const Snapshot&, std::span<const std::int32_t>, std::span<const std::int32_t>)>;
  void read(std::uint64_t frames, double length, double width, const FrameReader& f);
  // Closes and deletes the file.
  void remove();
  const std::filesystem::path& path() const { return path_; }

  // The hash of a spool's bytes (a multiple of 8 of them), continued from h.
  static std::uint64_t hash_bytes(std::uint64_t h, const void* data, std::size_t bytes);
  static constexpr std::uint64_t kHashSeed = 0x6770667472616a31ULL;

 private:
  [[noreturn]] void fail(const std::string& what, int err) const;
  std::filesystem::path path_;
  std::size_t particles_;
  int fd_ = -1;
  std::vector<double> buffer_;  // one frame as it is written
  std::uint64_t bytes_ = 0;
  std::uint64_t hash_ = kHashSeed;
};

}  // namespace gpf
