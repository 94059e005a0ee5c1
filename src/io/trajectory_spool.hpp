#pragma once
// Trajectory frames as the run makes them, appended to one file and synced at each checkpoint,
// then copied into run.h5 when the run ends: run.h5 is written once, whole, and a killed run
// resumes with the frames up to its checkpoint.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>

#include "engine/snapshot.hpp"

namespace gpf {

class TrajectorySpool {
 public:
  // A new spool (truncates), or with keep_bytes the first keep_bytes of an existing one (a
  // resumed run: the frames after its checkpoint are redone). Throws std::runtime_error naming
  // the file.
  TrajectorySpool(std::filesystem::path path, std::size_t particles);
  TrajectorySpool(std::filesystem::path path, std::size_t particles, std::uint64_t keep_bytes);
  ~TrajectorySpool();
  TrajectorySpool(const TrajectorySpool&) = delete;
  TrajectorySpool& operator=(const TrajectorySpool&) = delete;

  // Appends one frame: its step (collisions so far), time, positions and velocities.
  void append(std::int64_t step, const Snapshot& frame);
  // Flushes and syncs: the bytes counted so far are on disk.
  void sync();
  std::uint64_t bytes() const { return bytes_; }

  // Calls f(step, frame) for each of the first `frames` frames; frame carries length and width.
  void read(std::uint64_t frames, double length, double width,
            const std::function<void(std::int64_t, const Snapshot&)>& f);
  // Closes and deletes the file.
  void remove();
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::size_t particles_;
  std::FILE* file_ = nullptr;
  std::uint64_t bytes_ = 0;
};

}  // namespace gpf
