#include "h5md/h5md_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <map>
#include <stdexcept>
#include <type_traits>

#include "common/units.hpp"
#include "h5md/h5_handle.hpp"
#include "h5md/h5_support.hpp"
#include "io/atomic_file.hpp"

namespace gpf {
namespace {

using h5::Site;

// Samples of a time series kept in memory until a block is full: one HDF5 extend+write per
// block instead of per sample.
constexpr std::size_t kSeriesBlock = 4096;

// Target size of a trajectory chunk: several frames per chunk when frames are small (fewer,
// larger I/O operations), one frame per chunk otherwise (a frame is read or written whole).
// Small, because HDF5 allocates whole chunks: 1 MiB chunks made a 3-frame file of 1000 disks
// 2 MiB instead of 100 KiB.
constexpr std::size_t kChunkBytes = 64 << 10;
// Chunk of 1-D step/time/value datasets (8 KiB): a short series costs little space.
constexpr hsize_t kSeriesChunk = 1024;

struct Series {
  std::vector<std::int64_t> step;
  std::vector<double> time, value;
  h5::Dataset step_set, time_set, value_set;  // invalid until the first flush
  std::string unit, description;
  bool described = false;
};

// A link creation property list that creates missing intermediate groups, so that an
// observable path such as "profiles/Ux" needs no separate group bookkeeping.
h5::PropertyList intermediate_groups(const Site& site) {
  h5::PropertyList lcpl(site(H5Pcreate(H5P_LINK_CREATE), "create link property list"));
  site(H5Pset_create_intermediate_group(lcpl.get(), 1), "set intermediate groups");
  return lcpl;
}

h5::Group create_group(const Site& site, hid_t loc, const std::string& name) {
  h5::PropertyList lcpl = intermediate_groups(site);
  return h5::Group(site(H5Gcreate2(loc, name.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT),
                        "create group " + name));
}

// The creation properties of a fixed-size dataset of these dimensions: chunked (about 1 MiB a
// chunk at most, split along the first dimension) so that HDF5's Fletcher32 checksum guards its
// data, which every reader then verifies; contiguous only where chunks cannot be (scalars,
// empty datasets).
h5::PropertyList checked_layout(const Site& site, const std::vector<hsize_t>& dims,
                                const std::string& what) {
  h5::PropertyList dcpl(site(H5Pcreate(H5P_DATASET_CREATE), what));
  hsize_t count = dims.empty() ? 0 : 1;
  for (hsize_t d : dims) count *= d;
  if (count == 0) return dcpl;
  std::vector<hsize_t> chunk = dims;
  const hsize_t row = count / dims[0];
  chunk[0] = std::clamp<hsize_t>((hsize_t{1} << 17) / std::max<hsize_t>(row, 1), 1, dims[0]);
  site(H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data()), what);
  site(H5Pset_fletcher32(dcpl.get()), what);
  return dcpl;
}

// An empty dataset whose first dimension grows without bound (H5S_UNLIMITED requires chunks).
h5::Dataset create_extendible(const Site& site, hid_t loc, const std::string& name, hid_t type,
                              std::vector<hsize_t> row, std::vector<hsize_t> chunk,
                              int gzip_level = 0) {
  const std::string what = "create dataset " + name;
  std::vector<hsize_t> dims{0}, maxdims{H5S_UNLIMITED};
  dims.insert(dims.end(), row.begin(), row.end());
  maxdims.insert(maxdims.end(), row.begin(), row.end());
  h5::Dataspace space(
      site(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), maxdims.data()), what));
  h5::PropertyList dcpl(site(H5Pcreate(H5P_DATASET_CREATE), what));
  site(H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data()), what);
  if (gzip_level > 0) {
    if (H5Zfilter_avail(H5Z_FILTER_DEFLATE) <= 0)
      site.fail_plain(what + ": gzip requested but this HDF5 has no deflate filter");
    // Shuffling the bytes of doubles first is what makes deflate worthwhile on them.
    site(H5Pset_shuffle(dcpl.get()), what);
    site(H5Pset_deflate(dcpl.get(), static_cast<unsigned>(gzip_level)), what);
  }
  // Last, so that it sums what is stored: a reader finds any damaged chunk.
  site(H5Pset_fletcher32(dcpl.get()), what);
  h5::PropertyList lcpl = intermediate_groups(site);
  return h5::Dataset(site(
      H5Dcreate2(loc, name.c_str(), type, space.get(), lcpl.get(), dcpl.get(), H5P_DEFAULT), what));
}

// Grows the first dimension of set by rows and writes them (row-major data of mem_type).
void append_rows(const Site& site, hid_t set, hid_t mem_type, hsize_t rows, const void* data,
                 const std::string& what) {
  if (rows == 0) return;
  h5::Dataspace old(site(H5Dget_space(set), what));
  const int rank = site(H5Sget_simple_extent_ndims(old.get()), what);
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  site(H5Sget_simple_extent_dims(old.get(), dims.data(), nullptr), what);
  const hsize_t first = dims[0];
  dims[0] += rows;
  site(H5Dset_extent(set, dims.data()), what);

  h5::Dataspace file_space(site(H5Dget_space(set), what));
  std::vector<hsize_t> start(dims.size(), 0), count = dims;
  start[0] = first;
  count[0] = rows;
  site(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(),
                           nullptr),
       what);
  h5::Dataspace mem_space(site(H5Screate_simple(rank, count.data(), nullptr), what));
  site(H5Dwrite(set, mem_type, mem_space.get(), file_space.get(), H5P_DEFAULT, data), what);
}

// A 64-bit integer attribute (h5_support writes 32-bit ones), replacing one of the same name.
void write_int64_attribute(const Site& site, hid_t loc, const char* name, std::int64_t value) {
  const std::string what = std::string("write attribute ") + name;
  if (h5::has_attribute(site, loc, name)) site(H5Adelete(loc, name), what);
  h5::Dataspace space(site(H5Screate(H5S_SCALAR), what));
  h5::Attribute attr(
      site(H5Acreate2(loc, name, H5T_STD_I64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT), what));
  site(H5Awrite(attr.get(), H5T_NATIVE_INT64, &value), what);
}

// A `unit` attribute as the H5MD units module has it: scalar, variable-length ASCII, in the
// module's grammar (src/common/units.hpp).
void write_unit(const Site& site, hid_t loc, const std::string& unit) {
  h5::write_vl_ascii_attribute(site, loc, "unit", unit);
}

// Rows per chunk of a 2-D field: about 64, fewer for wide rows, so that a chunk stays within
// 1 MiB; a row wider than that is split into chunks of columns.
constexpr std::size_t kFieldChunkBytes = 1 << 20;
constexpr hsize_t kFieldChunkRows = 64;

void check_relative_path(const std::string& path, const char* what) {
  if (path.empty() || path.front() == '/' || path.back() == '/' ||
      path.find("//") != std::string::npos)
    throw std::invalid_argument(std::string(what) + " '" + path +
                                "' must be a relative path like \"profiles/Ux\"");
}

}  // namespace

struct H5mdWriter::Impl {
  std::filesystem::path final_path, partial_path;
  Site site;
  H5mdOptions options;
  UnitNames units;
  bool closed = false;

  h5::File file;
  h5::Group h5md, observables, parameters;

  // Trajectory, created with the first frame.
  std::size_t particles = 0;
  bool with_images = false;
  h5::Dataset position, velocity, image, step, time;
  std::vector<double> buffer;
  std::vector<std::int32_t> image_buffer;

  std::map<std::string, Series> series;

  Impl(const std::filesystem::path& path, const H5mdOptions& opts)
      : final_path(path),
        partial_path(path.string() + ".partial"),
        site(partial_path.string()),
        options(opts) {}

  void create(const H5mdHeader& header) {
    units = unit_names(header.scales.gravity);
    if (options.gzip_level < 0 || options.gzip_level > 9)
      throw std::invalid_argument("H5mdWriter: gzip_level must be 0-9");
    // Stay within the HDF5 1.8 file format so that every h5py and h5dump in use can read it.
    h5::PropertyList fapl(site(H5Pcreate(H5P_FILE_ACCESS), "create file access list"));
    site(H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V18, H5F_LIBVER_V18), "set file format");
    // The .partial name is this writer's own: a stale one is the remains of an aborted run and
    // goes first; a link planted there is refused, and H5F_ACC_EXCL (O_EXCL) creates a new file
    // rather than writing through whatever appears there in between.
    try {
      remove_stale_file(partial_path);
    } catch (const std::runtime_error& e) {
      site.fail_plain(e.what());
    }
    file = h5::File(site(H5Fcreate(partial_path.c_str(), H5F_ACC_EXCL, H5P_DEFAULT, fapl.get()),
                         "cannot create file"));

    h5md = create_group(site, file.get(), "/h5md");
    const std::array<int, 2> version{1, 1};
    h5::write_attribute(site, h5md.get(), "version", std::span<const int>(version));
    {
      h5::Group author = create_group(site, h5md.get(), "author");
      h5::write_attribute(site, author.get(), "name", header.author);
      if (!header.author_email.empty())
        h5::write_attribute(site, author.get(), "email", header.author_email);
      h5::Group creator = create_group(site, h5md.get(), "creator");
      h5::write_attribute(site, creator.get(), "name", kH5mdCreator);
      h5::write_attribute(site, creator.get(), "version", header.creator_version);
    }
    {
      // The units module: every `unit` attribute is a string of its grammar in gpf's unit
      // system, whose symbols the module's group defines (src/common/units.hpp).
      h5::Group module = create_group(site, h5md.get(), "modules/units");
      const std::array<int, 2> module_version{1, 0};
      h5::write_attribute(site, module.get(), "version", std::span<const int>(module_version));
      h5::write_vl_ascii_attribute(site, module.get(), "system", kUnitSystem);
      const UnitSymbols symbols = unit_symbols(header.scales.gravity);
      h5::write_attribute(site, module.get(), "d", symbols.d);
      h5::write_attribute(site, module.get(), "m", symbols.m);
      h5::write_attribute(site, module.get(), "tau", symbols.tau);
    }
    // gpf's own mark, in /parameters (whose layout H5MD leaves to the program): written now as 0
    // and set to 1 by close(), so that a reader that finds 0 knows the writer died.
    parameters = create_group(site, file.get(), "/parameters");
    h5::write_attribute(site, parameters.get(), "complete", 0);

    {
      h5::Group box = create_group(site, file.get(), "/particles/all/box");
      h5::write_attribute(site, box.get(), "dimension", 2);
      const std::vector<std::string> boundary{
          "periodic", header.boundary_y == BoundaryY::walls ? "none" : "periodic"};
      h5::write_attribute(site, box.get(), "boundary", boundary);
      const hsize_t two[1] = {2};
      h5::Dataspace space(site(H5Screate_simple(1, two, nullptr), "create box edges"));
      h5::PropertyList dcpl = checked_layout(site, {2}, "create /particles/all/box/edges");
      h5::Dataset edges(site(H5Dcreate2(box.get(), "edges", H5T_IEEE_F64LE, space.get(),
                                        H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
                             "create /particles/all/box/edges"));
      const double lw[2] = {header.length, header.width};
      site(H5Dwrite(edges.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, lw),
           "write /particles/all/box/edges");
      write_unit(site, edges.get(), units.length);
    }

    // The paper's scales, so that users can convert without knowing the scene.
    observables = create_group(site, file.get(), "/observables");
    const hid_t o = observables.get();
    const RunScales& s = header.scales;
    h5::write_attribute(site, o, "gravity", s.gravity ? 1 : 0);
    h5::write_attribute(site, o, "W", s.width);
    h5::write_vl_ascii_attribute(site, o, "W_unit", units.length);
    h5::write_attribute(site, o, "velocity_scale", s.velocity);
    h5::write_vl_ascii_attribute(site, o, "velocity_scale_unit", units.velocity);
    h5::write_attribute(site, o, "velocity_scale_definition", s.gravity ? "sqrt(g W)" : "sqrt(T0)");
    h5::write_attribute(site, o, "temperature_scale", s.temperature);
    h5::write_vl_ascii_attribute(site, o, "temperature_scale_unit", units.temperature);
    h5::write_attribute(site, o, "temperature_scale_definition", s.gravity ? "g W" : "T0");
  }

  void create_trajectory(std::size_t n, bool images) {
    particles = n;
    with_images = images;
    const std::size_t frame_bytes = n * 2 * sizeof(double);
    if (frame_bytes >= (std::size_t{1} << 32))
      throw std::invalid_argument("H5mdWriter: frames of more than 2^28 disks are not supported");
    const hsize_t frames_per_chunk = std::clamp<std::size_t>(kChunkBytes / frame_bytes, 1, 1024);
    const std::vector<hsize_t> row{n, 2}, chunk{frames_per_chunk, n, 2};
    position = create_extendible(site, file.get(), "/particles/all/position/value", H5T_IEEE_F64LE,
                                 row, chunk, options.gzip_level);
    velocity = create_extendible(site, file.get(), "/particles/all/velocity/value", H5T_IEEE_F64LE,
                                 row, chunk, options.gzip_level);
    write_unit(site, position.get(), units.length);
    write_unit(site, velocity.get(), units.velocity);
    step = create_extendible(site, file.get(), "/particles/all/position/step", H5T_STD_I64LE, {},
                             {kSeriesChunk});
    time = create_extendible(site, file.get(), "/particles/all/position/time", H5T_IEEE_F64LE, {},
                             {kSeriesChunk});
    write_unit(site, time.get(), units.time);
    // H5MD lets elements sampled together share step and time through hard links.
    site(H5Lcreate_hard(file.get(), "/particles/all/position/step", file.get(),
                        "/particles/all/velocity/step", H5P_DEFAULT, H5P_DEFAULT),
         "link /particles/all/velocity/step");
    site(H5Lcreate_hard(file.get(), "/particles/all/position/time", file.get(),
                        "/particles/all/velocity/time", H5P_DEFAULT, H5P_DEFAULT),
         "link /particles/all/velocity/time");
    if (!images) return;
    // H5MD's image element: integer counts of box edges, [frame][N][D], sampled with position
    // (so sharing its step and time); unit 1, since the counts are multiples of the edges.
    image = create_extendible(site, file.get(), "/particles/all/image/value", H5T_STD_I32LE, row,
                              chunk, options.gzip_level);
    write_unit(site, image.get(), unit::dimensionless);
    site(H5Lcreate_hard(file.get(), "/particles/all/position/step", file.get(),
                        "/particles/all/image/step", H5P_DEFAULT, H5P_DEFAULT),
         "link /particles/all/image/step");
    site(H5Lcreate_hard(file.get(), "/particles/all/position/time", file.get(),
                        "/particles/all/image/time", H5P_DEFAULT, H5P_DEFAULT),
         "link /particles/all/image/time");
  }

  void describe(Series& s) {
    write_unit(site, s.value_set.get(), s.unit);
    h5::write_attribute(site, s.value_set.get(), "description", s.description);
  }

  void flush_series(const std::string& name, Series& s) {
    if (s.value.empty()) return;
    const std::string base = "/observables/" + name;
    if (!s.value_set) {
      s.step_set =
          create_extendible(site, file.get(), base + "/step", H5T_STD_I64LE, {}, {kSeriesChunk});
      s.time_set =
          create_extendible(site, file.get(), base + "/time", H5T_IEEE_F64LE, {}, {kSeriesChunk});
      s.value_set =
          create_extendible(site, file.get(), base + "/value", H5T_IEEE_F64LE, {}, {kSeriesChunk});
      write_unit(site, s.time_set.get(), units.time);
      if (s.described) describe(s);
    }
    const hsize_t n = s.value.size();
    append_rows(site, s.step_set.get(), H5T_NATIVE_INT64, n, s.step.data(),
                "append to " + base + "/step");
    append_rows(site, s.time_set.get(), H5T_NATIVE_DOUBLE, n, s.time.data(),
                "append to " + base + "/time");
    append_rows(site, s.value_set.get(), H5T_NATIVE_DOUBLE, n, s.value.data(),
                "append to " + base + "/value");
    s.step.clear();
    s.time.clear();
    s.value.clear();
  }

  void flush_all_series() {
    for (auto& [name, s] : series) flush_series(name, s);
  }

  // Releases every HDF5 object but the file, in any state (their close status is moot: the
  // close of the file itself reports what matters).
  void release_objects() {
    position.reset();
    velocity.reset();
    image.reset();
    step.reset();
    time.reset();
    for (auto& [name, s] : series) {
      s.step_set.reset();
      s.time_set.reset();
      s.value_set.reset();
    }
    observables.reset();
    parameters.reset();
    h5md.reset();
  }
};

H5mdWriter::H5mdWriter(const std::filesystem::path& final_path, const H5mdHeader& header,
                       const H5mdOptions& options)
    : impl_(std::make_unique<Impl>(final_path, options)) {
  h5::silence_errors();
  impl_->create(header);
}

H5mdWriter::H5mdWriter(H5mdWriter&&) noexcept = default;
H5mdWriter& H5mdWriter::operator=(H5mdWriter&&) noexcept = default;

H5mdWriter::~H5mdWriter() {
  if (!impl_ || impl_->closed) return;
  // Abandoned: close what is open so the descriptor is released, but keep the .partial name
  // and the complete = 0 mark. Closing never throws here.
  impl_->release_objects();
  impl_->file.reset();
}

void H5mdWriter::append_frame(std::int64_t step, double time, const Snapshot& snapshot,
                              std::span<const std::int32_t> image_x,
                              std::span<const std::int32_t> image_y) {
  Impl& m = live();
  const std::size_t n = snapshot.x.size();
  if (snapshot.y.size() != n || snapshot.vx.size() != n || snapshot.vy.size() != n)
    throw std::invalid_argument("H5mdWriter::append_frame: snapshot arrays differ in length");
  if (n == 0) throw std::invalid_argument("H5mdWriter::append_frame: snapshot without disks");
  const bool images = !image_x.empty() || !image_y.empty();
  if (images && (image_x.size() != n || image_y.size() != n))
    throw std::invalid_argument("H5mdWriter::append_frame: " + std::to_string(n) + " disks, but " +
                                std::to_string(image_x.size()) + " and " +
                                std::to_string(image_y.size()) + " image counts");
  if (!m.position) m.create_trajectory(n, images);
  if (n != m.particles)
    throw std::invalid_argument("H5mdWriter::append_frame: " + std::to_string(n) +
                                " disks, but the trajectory has " + std::to_string(m.particles));
  if (images != m.with_images)
    throw std::invalid_argument(std::string("H5mdWriter::append_frame: a frame ") +
                                (images ? "with" : "without") + " image counts in a trajectory " +
                                (m.with_images ? "with" : "without") + " them");

  // H5MD stores (frame, particle, dimension): interleave the engine's separate arrays.
  m.buffer.resize(2 * n);
  for (std::size_t i = 0; i < n; ++i) {
    m.buffer[2 * i] = snapshot.x[i];
    m.buffer[2 * i + 1] = snapshot.y[i];
  }
  append_rows(m.site, m.position.get(), H5T_NATIVE_DOUBLE, 1, m.buffer.data(),
              "append to /particles/all/position/value");
  for (std::size_t i = 0; i < n; ++i) {
    m.buffer[2 * i] = snapshot.vx[i];
    m.buffer[2 * i + 1] = snapshot.vy[i];
  }
  append_rows(m.site, m.velocity.get(), H5T_NATIVE_DOUBLE, 1, m.buffer.data(),
              "append to /particles/all/velocity/value");
  if (images) {
    m.image_buffer.resize(2 * n);
    for (std::size_t i = 0; i < n; ++i) {
      m.image_buffer[2 * i] = image_x[i];
      m.image_buffer[2 * i + 1] = image_y[i];
    }
    append_rows(m.site, m.image.get(), H5T_NATIVE_INT32, 1, m.image_buffer.data(),
                "append to /particles/all/image/value");
  }
  append_rows(m.site, m.step.get(), H5T_NATIVE_INT64, 1, &step,
              "append to /particles/all/position/step");
  append_rows(m.site, m.time.get(), H5T_NATIVE_DOUBLE, 1, &time,
              "append to /particles/all/position/time");
}

void H5mdWriter::append_observable(const std::string& name, std::int64_t step, double time,
                                   double value) {
  Impl& m = live();
  auto it = m.series.find(name);
  if (it == m.series.end()) {
    check_relative_path(name, "time series name");
    it = m.series.emplace(name, Series{}).first;
  }
  Series& s = it->second;
  s.step.push_back(step);
  s.time.push_back(time);
  s.value.push_back(value);
  if (s.value.size() >= kSeriesBlock) m.flush_series(name, s);
}

void H5mdWriter::describe_observable(const std::string& name, const std::string& unit,
                                     const std::string& description) {
  Impl& m = live();
  check_relative_path(name, "time series name");
  Series& s = m.series[name];
  s.unit = unit;
  s.description = description;
  s.described = true;
  if (s.value_set) m.describe(s);
}

void H5mdWriter::write_field(const std::string& name, std::span<const std::int64_t> step,
                             std::span<const double> time, std::span<const double> value,
                             std::size_t columns, const std::string& unit,
                             const std::string& description) {
  Impl& m = live();
  check_relative_path(name, "field name");
  const std::size_t rows = step.size();
  if (columns == 0) throw std::invalid_argument("field " + name + ": no columns");
  if (time.size() != rows || value.size() != rows * columns)
    throw std::invalid_argument("field " + name + ": " + std::to_string(rows) + " steps, " +
                                std::to_string(time.size()) + " times and " +
                                std::to_string(value.size()) + " values for " +
                                std::to_string(columns) + " columns");
  const std::string base = "/observables/" + name;
  const hsize_t row_bytes = columns * sizeof(double);
  const hsize_t chunk_columns = std::min<hsize_t>(columns, kFieldChunkBytes / sizeof(double));
  const hsize_t chunk_rows = std::clamp<hsize_t>(kFieldChunkBytes / row_bytes, 1, kFieldChunkRows);
  h5::Dataset step_set =
      create_extendible(m.site, m.file.get(), base + "/step", H5T_STD_I64LE, {}, {kSeriesChunk});
  h5::Dataset time_set =
      create_extendible(m.site, m.file.get(), base + "/time", H5T_IEEE_F64LE, {}, {kSeriesChunk});
  h5::Dataset value_set = create_extendible(m.site, m.file.get(), base + "/value", H5T_IEEE_F64LE,
                                            {columns}, {chunk_rows, chunk_columns});
  write_unit(m.site, time_set.get(), m.units.time);
  write_unit(m.site, value_set.get(), unit);
  h5::write_attribute(m.site, value_set.get(), "description", description);
  append_rows(m.site, step_set.get(), H5T_NATIVE_INT64, rows, step.data(),
              "append to " + base + "/step");
  append_rows(m.site, time_set.get(), H5T_NATIVE_DOUBLE, rows, time.data(),
              "append to " + base + "/time");
  append_rows(m.site, value_set.get(), H5T_NATIVE_DOUBLE, rows, value.data(),
              "append to " + base + "/value");
}

void H5mdWriter::write_attributes(const std::string& path,
                                  const std::vector<H5mdAttribute>& attributes) {
  Impl& m = live();
  check_relative_path(path, "attribute location");
  const std::string full = "/observables/" + path;
  if (!h5::link_exists(m.file.get(), full)) create_group(m.site, m.file.get(), full);
  h5::Object object(m.site(H5Oopen(m.file.get(), full.c_str(), H5P_DEFAULT), "open " + full));
  const hid_t o = object.get();
  for (const H5mdAttribute& a : attributes) {
    const char* name = a.name.c_str();
    if (a.name.empty()) throw std::invalid_argument("attribute of " + full + " without a name");
    std::visit(
        [&](const auto& v) {
          using T = std::decay_t<decltype(v)>;
          if constexpr (std::is_same_v<T, std::int64_t>) {
            write_int64_attribute(m.site, o, name, v);
          } else if constexpr (std::is_same_v<T, std::pair<int, int>>) {
            const std::array<int, 2> pair{v.first, v.second};
            h5::write_attribute(m.site, o, name, std::span<const int>(pair));
          } else if constexpr (std::is_same_v<T, std::string>) {
            h5::write_attribute(m.site, o, name, std::string_view(v));
          } else {
            h5::write_attribute(m.site, o, name, v);
          }
        },
        a.value);
  }
}

void H5mdWriter::write(const std::vector<Observable>& observables) {
  Impl& m = live();
  for (const Observable& o : observables) {
    check_relative_path(o.path, "observable path");
    std::size_t count = 1;
    for (std::size_t d : o.shape) count *= d;
    if (count != o.values.size())
      throw std::invalid_argument("observable " + o.path + ": shape holds " +
                                  std::to_string(count) + " values, got " +
                                  std::to_string(o.values.size()));
    const std::string what = "write /observables/" + o.path;
    std::vector<hsize_t> dims(o.shape.begin(), o.shape.end());
    h5::Dataspace space(
        dims.empty()
            ? m.site(H5Screate(H5S_SCALAR), what)
            : m.site(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), what));
    h5::PropertyList lcpl = intermediate_groups(m.site);
    h5::PropertyList dcpl = checked_layout(m.site, dims, what);
    h5::Dataset set(m.site(H5Dcreate2(m.observables.get(), o.path.c_str(), H5T_IEEE_F64LE,
                                      space.get(), lcpl.get(), dcpl.get(), H5P_DEFAULT),
                           what));
    if (!o.values.empty())
      m.site(H5Dwrite(set.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, o.values.data()),
             what);
    write_unit(m.site, set.get(), o.unit);
    h5::write_attribute(m.site, set.get(), "description", o.description);
    // A scalar has no chunk, so no Fletcher32 checksum: its digest guards it.
    if (dims.empty()) h5::write_digest(m.site, set.get(), h5::digest_of(std::span(o.values)));
  }
}

void H5mdWriter::write_parameters(const std::string& scene_text, const std::string& command_line,
                                  std::uint64_t seed, const std::string& version,
                                  const std::string& commit) {
  Impl& m = live();
  const hid_t p = m.parameters.get();
  h5::write_string_dataset(m.site, p, "scene", scene_text);
  h5::write_string_dataset(m.site, p, "command_line", command_line);
  h5::write_string_dataset(m.site, p, "version", version);
  h5::write_string_dataset(m.site, p, "commit", commit);
  h5::Dataspace space(m.site(H5Screate(H5S_SCALAR), "write /parameters/seed"));
  h5::Dataset set(m.site(
      H5Dcreate2(p, "seed", H5T_STD_U64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
      "write /parameters/seed"));
  m.site(H5Dwrite(set.get(), H5T_NATIVE_UINT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, &seed),
         "write /parameters/seed");
  const std::int64_t seed_value = static_cast<std::int64_t>(seed);
  h5::write_digest(m.site, set.get(), h5::digest_of(std::span<const std::int64_t>(&seed_value, 1)));
  // Readers then require the digests of the datasets that have no chunk checksum.
  h5::write_attribute(m.site, p, h5::kDigestsAttribute, 1);
}

void H5mdWriter::flush() {
  Impl& m = live();
  m.flush_all_series();
  m.site(H5Fflush(m.file.get(), H5F_SCOPE_GLOBAL), "flush");
}

void H5mdWriter::close() {
  Impl& m = live();
  m.flush_all_series();
  h5::write_attribute(m.site, m.parameters.get(), "complete", 1);
  m.release_objects();
  m.closed = true;  // from here on the destructor has nothing left to do
  m.site(m.file.reset(), "close");

  // As write_file_atomically: data on disk before the rename publishes it, so that a crash
  // cannot leave an empty or partial file under the final name.
  auto sys_fail = [&](const std::string& what, int err) {
    throw std::runtime_error(m.partial_path.string() + ": " + what + ": " + std::strerror(err));
  };
  const int fd = ::open(m.partial_path.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
  if (fd < 0) sys_fail("cannot reopen to sync", errno);
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    sys_fail("fsync failed", err);
  }
  ::close(fd);
  if (::rename(m.partial_path.c_str(), m.final_path.c_str()) != 0)
    sys_fail("cannot rename to " + m.final_path.string(), errno);
  // Make the rename durable; failing here does not undo a completed write, so it is ignored.
  const std::filesystem::path dir =
      m.final_path.has_parent_path() ? m.final_path.parent_path() : ".";
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

H5mdWriter::Impl& H5mdWriter::live() {
  if (!impl_) throw std::logic_error("H5mdWriter: used after being moved from");
  if (impl_->closed)
    throw std::logic_error("H5mdWriter: " + impl_->final_path.string() + " is already closed");
  return *impl_;
}

const std::filesystem::path& H5mdWriter::path() const {
  return impl_->final_path;
}
const std::filesystem::path& H5mdWriter::partial_path() const {
  return impl_->partial_path;
}

}  // namespace gpf
