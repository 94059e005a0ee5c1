#pragma once
// The checkpoint container: a header that says what was run (the scene's text, its path, the
// overrides and the command line), the run's state as written by its parts, and a trailer with
// a checksum, so that a damaged or truncated file is refused as a whole instead of restoring a
// state that is subtly wrong. Written atomically: a crash leaves the previous checkpoint.
// The format's versions: docs/file-format.md#format-versions.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <istream>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include "engine/archive.hpp"

namespace gpf {

inline constexpr std::uint32_t kCheckpointVersion = 10;

struct CheckpointHeader {
  std::string scene_text, scene_path, command_line;
  std::string run_id;  // the run's id in its folder's manifest (io/run_folder.hpp)
  std::vector<std::string> overrides;
};

// Writes header, then whatever body writes, then the end tag and checksum, to path (atomically).
void write_checkpoint(const std::filesystem::path& path, const CheckpointHeader& header,
                      const std::function<void(std::ostream&, ArchiveWriter&)>& body);

// A checkpoint read back and verified (checksum, version); its body is read from `in`, through
// `archive` or by the parts' own load(std::istream&), followed by finish().
class CheckpointReader {
 public:
  // Throws std::runtime_error "<what is wrong>" (without the path: callers name the file).
  explicit CheckpointReader(const std::filesystem::path& path);
  const CheckpointHeader& header() const { return header_; }
  std::istream& in() { return in_; }
  ArchiveReader& archive() { return archive_; }
  // Checks the end tag: the body was read exactly as written.
  void finish() { archive_.expect("GPFCKEND"); }

 private:
  CheckpointHeader header_;
  std::ifstream in_;
  ArchiveReader archive_{in_};
};

}  // namespace gpf
