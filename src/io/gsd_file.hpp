#pragma once
// A minimal writer of GSD files (General Simulation Data, version 2.0 of the file layer), the
// format HOOMD-blue writes and OVITO, freud, VMD and gsd.hoomd read.
//
// Why gpf writes the format itself: Debian ships GSD only as the Python module python3-gsd
// (whose C file layer is compiled into it, without a header or library to link), and the file
// layer is small and fully specified (docs/export.md#gsd, after the GSD documentation's "File
// layer" page). This writer covers what an export needs and nothing more: one pass, frames in
// order, every chunk written once; no reading, no appending, no MPI.
//
// Layout written: the 256-byte header, then the data chunks in the order they were written,
// then the index (one 32-byte entry per chunk, sorted by frame and then by name id, closed by an
// all-zero entry) and the name list (the chunk names, each ended by a 0 byte, padded with zeros
// to a multiple of 64 bytes); the header, rewritten last, points at both. The file goes to a
// temporary beside its name and is renamed only by close() (AtomicFileWriter).
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "io/atomic_file.hpp"

namespace gpf {

// GSD's chunk types (gsd_type in the specification).
enum class GsdType : std::uint8_t {
  uint8 = 1,
  uint16 = 2,
  uint32 = 3,
  uint64 = 4,
  int8 = 5,
  int16 = 6,
  int32 = 7,
  int64 = 8,
  float32 = 9,
  float64 = 10,
};

// Versions as the header stores them: major << 16 | minor.
constexpr std::uint32_t gsd_version(std::uint32_t major, std::uint32_t minor) {
  return major << 16 | minor;
}

class GsdWriter {
 public:
  // application and schema: at most 63 bytes each (std::invalid_argument otherwise).
  GsdWriter(const std::filesystem::path& path, const std::string& application,
            const std::string& schema, std::uint32_t schema_version);

  // Appends a chunk of the current frame: an N x M array (row-major, M the fast index) of type.
  // A name appears at most once per frame; std::invalid_argument for a repeated name, an empty
  // name, M = 0 or more than 65535 different names.
  void write_chunk(const std::string& name, GsdType type, std::uint64_t N, std::uint32_t M,
                   const void* data);
  template <class T>
  void write_chunk(const std::string& name, GsdType type, std::span<const T> values,
                   std::uint32_t M = 1) {
    write_chunk(name, type, values.size() / M, M, values.data());
  }

  // Closes the current frame; the next chunk belongs to the next one.
  void end_frame();
  std::uint64_t frames() const { return frame_; }

  // Writes index, name list and header, syncs and renames the file to its name.
  // std::logic_error if a frame has chunks but was not ended.
  void close();

 private:
  struct Entry {
    std::uint64_t frame, N;
    std::int64_t location;
    std::uint32_t M;
    std::uint16_t id;
    GsdType type;
  };
  std::string header(std::uint64_t index_location, std::uint64_t index_entries,
                     std::uint64_t namelist_location, std::uint64_t namelist_entries) const;

  AtomicFileWriter file_;
  std::string application_, schema_;
  std::uint32_t schema_version_;
  std::map<std::string, std::uint16_t> ids_;
  std::vector<std::string> names_;  // by id
  std::vector<Entry> index_;
  std::size_t frame_start_ = 0;  // first entry of the current frame
  std::uint64_t frame_ = 0;
};

}  // namespace gpf
