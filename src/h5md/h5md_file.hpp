#pragma once
// Results of a run in one HDF5 file laid out after H5MD 1.1 (https://nongnu.org/h5md/), so that
// h5py, h5dump and H5MD-aware tools read it without gpf. The layout is described in
// docs/file-format.md. The file is written under "<name>.partial" and renamed only by close():
// a crashed or aborted run never leaves something that looks like a result.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "engine/config.hpp"
#include "engine/snapshot.hpp"
#include "stats/observable.hpp"

namespace gpf {

// Everything the file states about its origin and the simulated box.
struct H5mdHeader {
  std::string author;           // /h5md/author name (a person, H5MD requires it)
  std::string author_email;     // optional; written only when non-empty
  std::string creator_version;  // /h5md/creator version (gpf's version)
  RunScales scales;             // attributes of /observables
  double length = 0;            // box edges [L, W] in d
  double width = 0;
  BoundaryY boundary_y = BoundaryY::walls;  // x is always periodic
};

struct H5mdOptions {
  // gzip level 1-9 for the trajectory (position and velocity values), 0 = none. Off by default:
  // floating-point positions and velocities compress poorly, so gzip makes writing a trajectory
  // about 12x slower for files only about 18 % smaller.
  int gzip_level = 0;
};

// An attribute of a group below /observables: an integer (int as 32, std::int64_t as 64 bits),
// a double, an integer pair (a bin range, say) or a text.
using H5mdAttributeValue =
    std::variant<int, std::int64_t, double, std::pair<int, int>, std::string>;
struct H5mdAttribute {
  std::string name;
  H5mdAttributeValue value;
};

// The name every gpf file carries in /h5md/creator; the reader refuses other creators.
inline constexpr std::string_view kH5mdCreator = "gpf";

class H5mdWriter {
 public:
  // Creates final_path + ".partial" (replacing a stale one), writes /h5md, the box and the
  // scale attributes. Throws std::runtime_error naming the file if HDF5 fails.
  H5mdWriter(const std::filesystem::path& final_path, const H5mdHeader& header,
             const H5mdOptions& options = {});
  H5mdWriter(H5mdWriter&&) noexcept;
  H5mdWriter& operator=(H5mdWriter&&) noexcept;
  // Without close() the file is closed but keeps its .partial name.
  ~H5mdWriter();

  // Appends one frame to /particles/all/{position,velocity} and, when image_x and image_y are
  // given (one count per disk of the crossings of the periodic edges, Simulation::images), to
  // /particles/all/image, whose counts unwrap the positions. All frames must have the same
  // number of disks, and either all or none of them images (std::invalid_argument otherwise).
  void append_frame(std::int64_t step, double time, const Snapshot& snapshot,
                    std::span<const std::int32_t> image_x = {},
                    std::span<const std::int32_t> image_y = {});

  // Appends one sample of the time series /observables/<name>/{step,time,value}. Samples are
  // buffered and written in blocks, so calling this per sample is cheap.
  void append_observable(const std::string& name, std::int64_t step, double time, double value);
  // Unit and description of a time series (attributes of its value dataset); optional, any time.
  void describe_observable(const std::string& name, const std::string& unit,
                           const std::string& description);

  // Writes a whole time-dependent 2-D field as /observables/<name>/{step, time, value}, value
  // [rows][columns] row-major (rows = step.size()), float64, chunked (about 64 rows, at most
  // 1 MiB a chunk) and unlimited along time, with attributes unit and description on value as
  // a time series has them. std::invalid_argument if the sizes disagree, columns is 0 or the
  // name is empty or absolute.
  void write_field(const std::string& name, std::span<const std::int64_t> step,
                   std::span<const double> time, std::span<const double> value, std::size_t columns,
                   const std::string& unit, const std::string& description);
  // Puts attributes on /observables/<path> (a group, created if missing, or a dataset),
  // replacing any of the same name.
  void write_attributes(const std::string& path, const std::vector<H5mdAttribute>& attributes);

  // Writes each observable as /observables/<path> with attributes unit and description; a
  // scalar (empty shape) becomes a 0-D dataset. std::invalid_argument if values do not match
  // the shape or the path is empty or absolute.
  void write(const std::vector<Observable>& observables);

  // /parameters/{scene, command_line, version, commit} (strings) and seed (uint64).
  void write_parameters(const std::string& scene_text, const std::string& command_line,
                        std::uint64_t seed, const std::string& version, const std::string& commit);

  // Writes pending samples and HDF5's buffers to the OS (the file stays .partial).
  void flush();

  // Writes pending samples, marks the file complete, closes it, syncs it to disk and renames it
  // to its final name. Any use afterwards throws std::logic_error.
  void close();

  const std::filesystem::path& path() const;          // final name
  const std::filesystem::path& partial_path() const;  // name while writing

 private:
  struct Impl;
  Impl& live();  // the open file's state; std::logic_error after close() or a move
  std::unique_ptr<Impl> impl_;
};

}  // namespace gpf
