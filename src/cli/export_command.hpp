#pragma once
// gpf export: a run's stored trajectory (DIR/run.h5, /particles/all) as a GSD file (HOOMD-blue's
// format: OVITO, freud, gsd.hoomd) or as extended XYZ (ASE, OVITO, VMD). docs/export.md.
#include <filesystem>
#include <string>

namespace gpf {

struct ExportOptions {
  std::filesystem::path file;  // run.h5, or the run's directory
  std::string format;          // gsd | xyz; empty: from the extension of out
  std::filesystem::path out;   // empty: beside run.h5, run.gsd or run.xyz
  std::string frames;          // A:B (0-based, B excluded), K, A: or :B; empty: all
  bool quiet = false;
  bool force = false;  // --force: replace an existing file at out
};

struct FrameRange {
  std::size_t first = 0, end = 0;  // [first, end)
};

// Parses --frames for a trajectory of `frames` frames: "A:B" (B excluded), "A:" (to the end),
// ":B", "K" (frame K alone) or "" (all); A and B may be negative, counting from the end as in
// Python. Throws std::invalid_argument with a message that names what is allowed.
FrameRange parse_frame_range(const std::string& text, std::size_t frames);

int export_command(const ExportOptions& options);

}  // namespace gpf
