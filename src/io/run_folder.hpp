#pragma once
// A run's output folder (docs/scenes.md#the-output-folder).
//
// The lock: DIR/gpf.lock, flock()ed for the life of a run or a resume, so that two runs never
// write into one folder; the second gets one error naming the folder and the holder's pid and
// host. The kernel drops the lock with the process, so a killed run never leaves it held.
//
// The manifest: DIR/gpf-manifest.json lists every file the run writes, before it writes it
// (frames a block ahead). gpf removes only files a manifest lists, and never writes over a
// file that no manifest lists: a folder that holds such a file in the run's way is refused. A
// new run into a folder that holds another run (a checkpoint, results, or files a dead run
// left) is refused unless it replaces that run (--force), which removes exactly what the old
// run's manifest lists.
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace gpf {

// Why a folder cannot be used: another live run holds it (busy: try again later), or what it
// holds stands in the way of what was asked (refused: another --out, or --force, or moving a
// file away), or the folder itself fails (unusable: permissions, I/O).
class RunFolderError : public std::runtime_error {
 public:
  enum class Kind { busy, refused, unusable };
  RunFolderError(Kind kind, const std::string& message)
      : std::runtime_error(message), kind_(kind) {}
  Kind kind() const { return kind_; }

 private:
  Kind kind_;
};

// What a run writes besides run.h5 and summary.json (always written, but by gpf render).
struct RunOutputs {
  bool results = true;       // run.h5, summary.json, checkpoint.gpf (false: gpf render's folder)
  bool checkpoints = false;  // checkpoint.gpf
  bool trajectory = false;   // trajectory.partial
  bool frames = false;       // frames/frame_%06d.png
  bool movie = false;        // movie-parts/ while running, then movie.mp4
  bool spacetime = false;    // spacetime.png
};

class RunFolder {
 public:
  static constexpr const char* kLockName = "gpf.lock";
  static constexpr const char* kManifestName = "gpf-manifest.json";
  // Frames are listed this many ahead of the last one drawn (one manifest write per block).
  static constexpr std::uint64_t kFrameBlock = 256;

  // Locks dir, which must exist. Throws RunFolderError: busy naming dir and the holder.
  explicit RunFolder(std::filesystem::path dir);
  ~RunFolder();  // releases the lock (and removes the lock file)
  RunFolder(const RunFolder&) = delete;
  RunFolder& operator=(const RunFolder&) = delete;

  // A new run: throws RunFolderError (refused) if the folder holds another run and replace is
  // false, or a file in the run's way that no manifest lists, or a symbolic link where the run
  // writes. Changes nothing.
  void check_new_run(const RunOutputs& outputs, bool replace) const;
  // check_new_run, then removes the old run's files (those its manifest lists) and writes this
  // run's manifest. name goes into the manifest (for people reading it).
  void begin_new_run(const RunOutputs& outputs, bool replace, const std::string& name);
  // A resumed run: reads the manifest; throws RunFolderError (refused) if there is none or it
  // belongs to another run than run_id (the checkpoint's).
  void begin_resume(const std::string& run_id);

  // Lists frames 0 .. end-1 (and a block beyond) in the manifest before they are written.
  void cover_frames(std::uint64_t end);
  // The run has written its results, frames 0 .. frames_drawn-1 among them: marks the manifest
  // finished, lists exactly those frames, and drops from it the files the run removed
  // (checkpoint, trajectory spool, movie parts).
  void finish(std::uint64_t frames_drawn);

  const std::filesystem::path& dir() const { return dir_; }
  const std::string& run_id() const { return run_id_; }

 private:
  struct Manifest {
    bool present = false;
    std::string run, name, state;
    std::vector<std::string> files, created_dirs;
    std::vector<std::int64_t> pids;  // the processes that wrote the run (their temporaries)
    bool frames = false, movie_parts = false;
    std::uint64_t frames_end = 0;
  };
  static Manifest read_manifest(const std::filesystem::path& dir);
  void write_manifest() const;
  // The old run's files that exist now (relative paths), for messages and removal.
  static std::vector<std::string> existing_files(const std::filesystem::path& dir,
                                                 const Manifest& m);
  std::vector<std::string> in_the_way(const RunOutputs& outputs, const Manifest& old) const;

  std::filesystem::path dir_;
  int lock_fd_ = -1;
  std::string run_id_;
  Manifest manifest_;
};

}  // namespace gpf
