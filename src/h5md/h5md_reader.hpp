#pragma once
// Reads back what H5mdWriter wrote. Opening validates the file, so that a later step (gpf render
// re-rendering a stored run, plots) fails with one clear message instead of on a missing
// dataset deep inside: a missing file, a non-HDF5 or truncated file, a file without /h5md or
// from another program, or one whose writer never finished are all refused, naming the file.
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/snapshot.hpp"
#include "h5md/h5md_file.hpp"
#include "stats/observable.hpp"

namespace gpf {

struct StoredSeries {
  std::vector<std::int64_t> step;
  std::vector<double> time;
  std::vector<double> value;
  std::string unit, description;  // empty if the writer gave none
};

// A time-dependent 2-D observable: one row of columns per step.
struct TimeField {
  std::vector<std::int64_t> step;
  std::vector<double> time;
  std::size_t rows = 0, columns = 0;
  std::vector<double> value;  // [rows][columns], row-major
  std::string unit, description;
};

struct H5mdParameters {
  std::string scene, command_line, version;
  std::string commit;  // "" in files of builds that did not record it
  std::uint64_t seed = 0;
};

class H5mdReader {
 public:
  // Opens and validates; throws std::runtime_error "<file>: <what is wrong>".
  explicit H5mdReader(const std::filesystem::path& path);
  H5mdReader(H5mdReader&&) noexcept;
  H5mdReader& operator=(H5mdReader&&) noexcept;
  ~H5mdReader();

  const H5mdHeader& header() const;

  // Time-independent observables (results), as paths relative to /observables, sorted.
  std::vector<std::string> observables() const;
  Observable read(const std::string& path) const;

  // Time series (groups with step, time and a 1-D value under /observables), sorted.
  std::vector<std::string> series() const;
  StoredSeries read_series(const std::string& name) const;

  // Time-dependent 2-D fields (groups with step, time and a 2-D value), sorted.
  std::vector<std::string> fields() const;
  TimeField read_field(const std::string& name) const;

  // The attributes of /observables/<path> (a group or a dataset; "" for /observables itself):
  // integers as std::int64_t (one value) or std::pair<int, int> (two), doubles, texts.
  // Attributes of other shapes or types are left out.
  std::map<std::string, H5mdAttributeValue> read_attributes(const std::string& path) const;

  // Trajectory: number of stored frames (0 without one) and disks per frame.
  std::size_t frames() const;
  std::size_t particles() const;
  // Fills out (time, box, positions, velocities) from frame k < frames(); returns its step.
  std::int64_t read_frame(std::size_t k, Snapshot& out) const;
  // Whether the trajectory has /particles/all/image (files of earlier gpf builds have none).
  bool has_images() const;
  // Each disk's image counts in frame k < frames(): its unwrapped position is
  // (x + image_x L, y + image_y W). Throws if the file has no images.
  void read_images(std::size_t k, std::vector<std::int32_t>& image_x,
                   std::vector<std::int32_t>& image_y) const;

  std::optional<H5mdParameters> parameters() const;

  const std::filesystem::path& path() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace gpf
