#include "h5md/h5md_reader.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>
#include <system_error>

#include "h5md/h5_handle.hpp"
#include "h5md/h5_support.hpp"

namespace gpf {
namespace {

using h5::Site;

std::vector<hsize_t> dims_of(const Site& site, hid_t set, const std::string& what) {
  h5::Dataspace space(site(H5Dget_space(set), what));
  const int rank = site(H5Sget_simple_extent_ndims(space.get()), what);
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0) site(H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr), what);
  return dims;
}

// Whole dataset converted to T (HDF5 converts integer and float widths on read).
template <class T>
std::vector<T> read_all(const Site& site, hid_t set, hid_t mem_type, const std::string& what) {
  std::size_t n = 1;
  for (hsize_t d : dims_of(site, set, what)) n *= d;
  std::vector<T> values(n);
  if (n > 0) site(H5Dread(set, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), what);
  return values;
}

std::string optional_string_attribute(const Site& site, hid_t loc, const char* name) {
  if (!h5::has_attribute(site, loc, name)) return "";
  auto v = h5::read_string_attribute(site, loc, name);
  return v.empty() ? "" : v.front();
}

// What gpf never writes, so that a file holding it is damaged (or was changed by another
// program): infinities, and magnitudes beyond any a scene within its ranges can produce. NaN is
// gpf's "not defined" (an empty bin's temperature, a fit that failed) and passes, except where
// nan_allowed is false.
constexpr double kLargestValue = 1e200;

void check_values(const Site& site, const std::string& dataset, const std::vector<double>& values,
                  bool nan_allowed = true, double lo = -kLargestValue, double hi = kLargestValue) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double v = values[i];
    if (v >= lo && v <= hi) continue;
    if (v != v && nan_allowed) continue;
    site.fail_plain(fmt::format(
        "{} holds {} at index {}, which gpf never writes there{}: the "
        "file is damaged",
        dataset, v, i,
        lo > -kLargestValue || hi < kLargestValue ? fmt::format(" (allowed: {} to {})", lo, hi)
                                                  : std::string()));
  }
}

std::string basename_of(const std::string& path) {
  const auto slash = path.rfind('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

std::string parent_of(const std::string& path) {
  const auto slash = path.rfind('/');
  return slash == std::string::npos ? "" : path.substr(0, slash);
}

}  // namespace

struct H5mdReader::Impl {
  std::filesystem::path path;
  Site site;
  h5::File file;
  H5mdHeader header;
  std::vector<std::string> observables, series, fields;
  // Trajectory datasets, open for repeated frame reads (invalid without a trajectory).
  h5::Dataset position, velocity, image, step, time;  // image invalid in files without one
  std::size_t frames = 0, particles = 0;
  bool digests = false;  // the datasets without a chunk checksum carry digests

  explicit Impl(const std::filesystem::path& p) : path(p), site(p.string()) {}

  void open() {
    std::error_code ec;
    const auto status = std::filesystem::status(path, ec);
    if (!std::filesystem::exists(status)) site.fail_plain("no such file");
    if (!std::filesystem::is_regular_file(status)) site.fail_plain("not a regular file");
    // H5Fis_hdf5 only looks for the signature: a text file or a PNG is told apart from a damaged
    // HDF5 file, which fails in H5Fopen below.
    const htri_t is_hdf5 = H5Fis_hdf5(path.c_str());
    if (is_hdf5 < 0) site.fail("cannot read");
    if (is_hdf5 == 0) site.fail_plain("not an HDF5 file");
    file = h5::File(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
    if (!file) site.fail("damaged or truncated HDF5 file, cannot open it");

    const hid_t f = file.get();
    if (!h5::link_exists(f, "/h5md")) site.fail_plain("not an H5MD file (no /h5md group)");
    h5::Group h5md(site(H5Gopen2(f, "/h5md", H5P_DEFAULT), "open /h5md"));
    if (!h5::has_attribute(site, h5md.get(), "version"))
      site.fail_plain("not an H5MD file (/h5md has no version attribute)");
    const auto version = h5::read_int_attribute(site, h5md.get(), "version");
    if (version.size() != 2 || version[0] != 1)
      site.fail_plain("unsupported H5MD version (this reader knows 1.x)");

    std::string creator;
    if (h5::link_exists(f, "/h5md/creator")) {
      h5::Group c(site(H5Gopen2(f, "/h5md/creator", H5P_DEFAULT), "open /h5md/creator"));
      creator = optional_string_attribute(site, c.get(), "name");
      header.creator_version = optional_string_attribute(site, c.get(), "version");
    }
    if (creator != kH5mdCreator)
      site.fail_plain("written by '" + creator + "', not by gpf (/h5md/creator name)");
    // The complete mark is an attribute of /parameters; files of earlier gpf builds have it on
    // /h5md.
    bool complete = false;
    const auto complete_in = [&](const char* group) {
      if (!h5::link_exists(f, group)) return false;
      h5::Group g(site(H5Gopen2(f, group, H5P_DEFAULT), std::string("open ") + group));
      if (!h5::has_attribute(site, g.get(), "complete")) return false;
      complete = h5::read_int_attribute(site, g.get(), "complete") == std::vector<long long>{1};
      return true;
    };
    if (!complete_in("/parameters")) complete_in("/h5md");
    if (h5::link_exists(f, "/parameters")) {
      h5::Group p(site(H5Gopen2(f, "/parameters", H5P_DEFAULT), "open /parameters"));
      digests =
          h5::has_attribute(site, p.get(), h5::kDigestsAttribute) &&
          h5::read_int_attribute(site, p.get(), h5::kDigestsAttribute) == std::vector<long long>{1};
    }
    if (!complete)
      site.fail_plain(
          "incomplete: the run that wrote it did not finish (no complete mark in /parameters)");

    if (h5::link_exists(f, "/h5md/author")) {
      h5::Group a(site(H5Gopen2(f, "/h5md/author", H5P_DEFAULT), "open /h5md/author"));
      header.author = optional_string_attribute(site, a.get(), "name");
      header.author_email = optional_string_attribute(site, a.get(), "email");
    }
    read_box();
    read_observables();
    open_trajectory();
    // The scene is what every reader rebuilds the run from: a changed one is refused at once.
    if (digests) read_parameters();
  }

  void read_box() {
    const char* what = "read /particles/all/box";
    if (!h5::link_exists(file.get(), "/particles/all/box"))
      site.fail_plain("no /particles/all/box");
    h5::Group box(site(H5Gopen2(file.get(), "/particles/all/box", H5P_DEFAULT), what));
    const auto boundary = h5::read_string_attribute(site, box.get(), "boundary");
    if (boundary.size() != 2) site.fail_plain("/particles/all/box boundary is not 2-D");
    header.boundary_y = boundary[1] == "none" ? BoundaryY::walls : BoundaryY::periodic;
    h5::Dataset edges(site(H5Dopen2(box.get(), "edges", H5P_DEFAULT), what));
    const auto lw = read_all<double>(site, edges.get(), H5T_NATIVE_DOUBLE, what);
    if (lw.size() != 2) site.fail_plain("/particles/all/box/edges does not hold 2 values");
    header.length = lw[0];
    header.width = lw[1];
  }

  void read_observables() {
    if (!h5::link_exists(file.get(), "/observables")) return;
    h5::Group g(site(H5Gopen2(file.get(), "/observables", H5P_DEFAULT), "open /observables"));
    const hid_t o = g.get();
    RunScales& s = header.scales;
    if (h5::has_attribute(site, o, "gravity"))
      s.gravity = h5::read_int_attribute(site, o, "gravity").at(0) != 0;
    if (h5::has_attribute(site, o, "W")) s.width = h5::read_double_attribute(site, o, "W");
    if (h5::has_attribute(site, o, "velocity_scale"))
      s.velocity = h5::read_double_attribute(site, o, "velocity_scale");
    if (h5::has_attribute(site, o, "temperature_scale"))
      s.temperature = h5::read_double_attribute(site, o, "temperature_scale");

    // Every dataset below /observables; a group holding value and step is a time series.
    struct Visit {
      std::set<std::string> datasets;
    } visit;
    auto callback = [](hid_t group, const char* name, const H5L_info_t* info,
                       void* data) -> herr_t {
      if (info->type != H5L_TYPE_HARD) return 0;
      const hid_t obj = H5Oopen(group, name, H5P_DEFAULT);
      if (obj < 0) return -1;
      if (H5Iget_type(obj) == H5I_DATASET) static_cast<Visit*>(data)->datasets.insert(name);
      H5Oclose(obj);
      return 0;
    };
    site(H5Lvisit(o, H5_INDEX_NAME, H5_ITER_INC, callback, &visit), "list /observables");
    std::set<std::string> series_set;
    for (const auto& d : visit.datasets) {
      const std::string parent = parent_of(d);
      if (basename_of(d) == "value" && !parent.empty() && visit.datasets.count(parent + "/step"))
        series_set.insert(parent);
    }
    for (const auto& d : visit.datasets) {
      const std::string parent = parent_of(d);
      const std::string base = basename_of(d);
      const bool in_series =
          series_set.count(parent) && (base == "value" || base == "step" || base == "time");
      if (!in_series) observables.push_back(d);
    }
    // A 2-D value makes the series a field.
    for (const auto& name : series_set) {
      const std::string what = "open /observables/" + name + "/value";
      h5::Dataset value(site(H5Dopen2(o, (name + "/value").c_str(), H5P_DEFAULT), what));
      (dims_of(site, value.get(), what).size() == 2 ? fields : series).push_back(name);
    }
  }

  void open_trajectory() {
    const hid_t f = file.get();
    if (!h5::link_exists(f, "/particles/all/position/value")) return;
    const std::string what = "open the trajectory in /particles/all";
    position = h5::Dataset(site(H5Dopen2(f, "/particles/all/position/value", H5P_DEFAULT), what));
    velocity = h5::Dataset(site(H5Dopen2(f, "/particles/all/velocity/value", H5P_DEFAULT), what));
    step = h5::Dataset(site(H5Dopen2(f, "/particles/all/position/step", H5P_DEFAULT), what));
    time = h5::Dataset(site(H5Dopen2(f, "/particles/all/position/time", H5P_DEFAULT), what));
    const auto p = dims_of(site, position.get(), what);
    const auto v = dims_of(site, velocity.get(), what);
    const auto s = dims_of(site, step.get(), what);
    const auto t = dims_of(site, time.get(), what);
    if (p.size() != 3 || p[2] != 2 || p != v || s.size() != 1 || t.size() != 1 || s[0] != p[0] ||
        t[0] != p[0])
      site.fail_plain("inconsistent trajectory: position, velocity, step and time disagree");
    frames = p[0];
    particles = p[1];
    if (!h5::link_exists(f, "/particles/all/image/value")) return;
    image = h5::Dataset(site(H5Dopen2(f, "/particles/all/image/value", H5P_DEFAULT), what));
    if (dims_of(site, image.get(), what) != p)
      site.fail_plain(
          "inconsistent trajectory: /particles/all/image/value is not of the shape "
          "of position");
  }

  // The run's parameters, each checked against its digest (in files that have them).
  std::optional<H5mdParameters> read_parameters() const {
    const Impl& m = *this;
    if (!h5::link_exists(m.file.get(), "/parameters/scene")) return std::nullopt;
    h5::Group g(m.site(H5Gopen2(m.file.get(), "/parameters", H5P_DEFAULT), "open /parameters"));
    H5mdParameters p;
    // Each text checked against its digest: the scene is what every reader rebuilds the run from.
    const auto text = [&](const char* name) {
      std::string value = h5::read_string_dataset(m.site, g.get(), name);
      if (m.digests) {
        h5::Dataset set(
            m.site(H5Dopen2(g.get(), name, H5P_DEFAULT), std::string("read /parameters/") + name));
        h5::check_digest(m.site, set.get(), std::string("/parameters/") + name, h5::digest(value));
      }
      return value;
    };
    p.scene = text("scene");
    p.command_line = text("command_line");
    p.version = text("version");
    if (h5::link_exists(g.get(), "commit")) p.commit = text("commit");
    h5::Dataset seed(m.site(H5Dopen2(g.get(), "seed", H5P_DEFAULT), "read /parameters/seed"));
    m.site(H5Dread(seed.get(), H5T_NATIVE_UINT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, &p.seed),
           "read /parameters/seed");
    if (m.digests) {
      const std::int64_t seed_value = static_cast<std::int64_t>(p.seed);
      h5::check_digest(m.site, seed.get(), "/parameters/seed",
                       h5::digest_of(std::span<const std::int64_t>(&seed_value, 1)));
    }
    return p;
  }

  // Reads frame k of a (frames, N, 2) dataset into buf (N * 2 values).
  void read_slab(hid_t set, std::size_t k, std::vector<double>& buf, const char* what) const {
    h5::Dataspace file_space(site(H5Dget_space(set), what));
    const hsize_t start[3] = {k, 0, 0}, count[3] = {1, particles, 2};
    site(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, count, nullptr),
         what);
    h5::Dataspace mem(site(H5Screate_simple(3, count, nullptr), what));
    buf.resize(particles * 2);
    site(H5Dread(set, H5T_NATIVE_DOUBLE, mem.get(), file_space.get(), H5P_DEFAULT, buf.data()),
         what);
  }

  template <class T>
  T read_element(hid_t set, hid_t mem_type, std::size_t k, const char* what) const {
    h5::Dataspace file_space(site(H5Dget_space(set), what));
    const hsize_t start[1] = {k}, count[1] = {1};
    site(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, count, nullptr),
         what);
    h5::Dataspace mem(site(H5Screate_simple(1, count, nullptr), what));
    T value{};
    site(H5Dread(set, mem_type, mem.get(), file_space.get(), H5P_DEFAULT, &value), what);
    return value;
  }
};

H5mdReader::H5mdReader(const std::filesystem::path& path) : impl_(std::make_unique<Impl>(path)) {
  h5::silence_errors();
  impl_->open();
}

H5mdReader::H5mdReader(H5mdReader&&) noexcept = default;
H5mdReader& H5mdReader::operator=(H5mdReader&&) noexcept = default;
H5mdReader::~H5mdReader() = default;

const H5mdHeader& H5mdReader::header() const {
  return impl_->header;
}
const std::filesystem::path& H5mdReader::path() const {
  return impl_->path;
}
std::vector<std::string> H5mdReader::observables() const {
  return impl_->observables;
}
std::vector<std::string> H5mdReader::series() const {
  return impl_->series;
}
std::vector<std::string> H5mdReader::fields() const {
  return impl_->fields;
}
std::size_t H5mdReader::frames() const {
  return impl_->frames;
}
std::size_t H5mdReader::particles() const {
  return impl_->particles;
}

Observable H5mdReader::read(const std::string& path) const {
  const Impl& m = *impl_;
  if (!std::binary_search(m.observables.begin(), m.observables.end(), path))
    m.site.fail_plain("no observable /observables/" + path);
  const std::string what = "read /observables/" + path;
  h5::Group g(m.site(H5Gopen2(m.file.get(), "/observables", H5P_DEFAULT), what));
  h5::Dataset set(m.site(H5Dopen2(g.get(), path.c_str(), H5P_DEFAULT), what));
  h5::Datatype type(m.site(H5Dget_type(set.get()), what));
  const H5T_class_t cls = H5Tget_class(type.get());
  if (cls != H5T_FLOAT && cls != H5T_INTEGER) m.site.fail_plain(what + ": not numeric");
  Observable o;
  o.path = path;
  for (hsize_t d : dims_of(m.site, set.get(), what)) o.shape.push_back(d);
  o.values = read_all<double>(m.site, set.get(), H5T_NATIVE_DOUBLE, what);
  if (m.digests && o.shape.empty())
    h5::check_digest(m.site, set.get(), "/observables/" + path,
                     h5::digest_of(std::span<const double>(o.values)));
  // An area fraction lies in [0, 1]; everything else only has to be a number gpf can write.
  if (path == "profiles/nu")
    check_values(m.site, "/observables/" + path, o.values, false, 0.0, 1.0);
  else
    check_values(m.site, "/observables/" + path, o.values);
  o.unit = optional_string_attribute(m.site, set.get(), "unit");
  o.description = optional_string_attribute(m.site, set.get(), "description");
  return o;
}

StoredSeries H5mdReader::read_series(const std::string& name) const {
  const Impl& m = *impl_;
  if (!std::binary_search(m.series.begin(), m.series.end(), name))
    m.site.fail_plain("no time series /observables/" + name);
  const std::string base = "/observables/" + name;
  const std::string what = "read " + base;
  h5::Group g(m.site(H5Gopen2(m.file.get(), base.c_str(), H5P_DEFAULT), what));
  StoredSeries s;
  {
    h5::Dataset d(m.site(H5Dopen2(g.get(), "step", H5P_DEFAULT), what));
    s.step = read_all<std::int64_t>(m.site, d.get(), H5T_NATIVE_INT64, what);
  }
  if (h5::link_exists(g.get(), "time")) {
    h5::Dataset d(m.site(H5Dopen2(g.get(), "time", H5P_DEFAULT), what));
    s.time = read_all<double>(m.site, d.get(), H5T_NATIVE_DOUBLE, what);
  }
  h5::Dataset d(m.site(H5Dopen2(g.get(), "value", H5P_DEFAULT), what));
  s.value = read_all<double>(m.site, d.get(), H5T_NATIVE_DOUBLE, what);
  check_values(m.site, base + "/time", s.time, false);
  check_values(m.site, base + "/value", s.value);
  s.unit = optional_string_attribute(m.site, d.get(), "unit");
  s.description = optional_string_attribute(m.site, d.get(), "description");
  return s;
}

TimeField H5mdReader::read_field(const std::string& name) const {
  const Impl& m = *impl_;
  if (!std::binary_search(m.fields.begin(), m.fields.end(), name))
    m.site.fail_plain("no field /observables/" + name);
  const std::string base = "/observables/" + name;
  const std::string what = "read " + base;
  h5::Group g(m.site(H5Gopen2(m.file.get(), base.c_str(), H5P_DEFAULT), what));
  TimeField f;
  {
    h5::Dataset d(m.site(H5Dopen2(g.get(), "step", H5P_DEFAULT), what));
    f.step = read_all<std::int64_t>(m.site, d.get(), H5T_NATIVE_INT64, what);
  }
  if (h5::link_exists(g.get(), "time")) {
    h5::Dataset d(m.site(H5Dopen2(g.get(), "time", H5P_DEFAULT), what));
    f.time = read_all<double>(m.site, d.get(), H5T_NATIVE_DOUBLE, what);
  }
  h5::Dataset d(m.site(H5Dopen2(g.get(), "value", H5P_DEFAULT), what));
  const auto dims = dims_of(m.site, d.get(), what);
  f.rows = dims.at(0);
  f.columns = dims.at(1);
  if (f.step.size() != f.rows || (!f.time.empty() && f.time.size() != f.rows))
    m.site.fail_plain(what + ": step, time and value disagree in length");
  f.value = read_all<double>(m.site, d.get(), H5T_NATIVE_DOUBLE, what);
  check_values(m.site, base + "/time", f.time, false);
  check_values(m.site, base + "/value", f.value);
  f.unit = optional_string_attribute(m.site, d.get(), "unit");
  f.description = optional_string_attribute(m.site, d.get(), "description");
  return f;
}

std::map<std::string, H5mdAttributeValue> H5mdReader::read_attributes(
    const std::string& path) const {
  const Impl& m = *impl_;
  const std::string full = path.empty() ? "/observables" : "/observables/" + path;
  if (!h5::link_exists(m.file.get(), full)) m.site.fail_plain("no " + full);
  const std::string what = "read the attributes of " + full;
  h5::Object object(m.site(H5Oopen(m.file.get(), full.c_str(), H5P_DEFAULT), what));
  const hid_t o = object.get();
  std::vector<std::string> names;
  auto collect = [](hid_t, const char* name, const H5A_info_t*, void* data) -> herr_t {
    static_cast<std::vector<std::string>*>(data)->emplace_back(name);
    return 0;
  };
  m.site(H5Aiterate2(o, H5_INDEX_NAME, H5_ITER_INC, nullptr, collect, &names), what);
  std::map<std::string, H5mdAttributeValue> out;
  for (const std::string& name : names) {
    const char* n = name.c_str();
    h5::Attribute a(m.site(H5Aopen(o, n, H5P_DEFAULT), what));
    h5::Datatype type(m.site(H5Aget_type(a.get()), what));
    h5::Dataspace space(m.site(H5Aget_space(a.get()), what));
    const hssize_t points = m.site(H5Sget_simple_extent_npoints(space.get()), what);
    switch (H5Tget_class(type.get())) {
      case H5T_INTEGER: {
        const auto v = h5::read_int_attribute(m.site, o, n);
        if (points == 1) out[name] = std::int64_t(v[0]);
        if (points == 2) out[name] = std::pair<int, int>(int(v[0]), int(v[1]));
        break;
      }
      case H5T_FLOAT:
        if (points == 1) out[name] = h5::read_double_attribute(m.site, o, n);
        break;
      case H5T_STRING: {
        auto v = h5::read_string_attribute(m.site, o, n);
        if (v.size() == 1) out[name] = std::move(v[0]);
        break;
      }
      default:
        break;
    }
  }
  return out;
}

std::int64_t H5mdReader::read_frame(std::size_t k, Snapshot& out) const {
  const Impl& m = *impl_;
  if (k >= m.frames)
    m.site.fail_plain("no frame " + std::to_string(k) + " (the file holds " +
                      std::to_string(m.frames) + ")");
  std::vector<double> buf;
  const std::size_t n = m.particles;
  out.x.resize(n);
  out.y.resize(n);
  out.vx.resize(n);
  out.vy.resize(n);
  m.read_slab(m.position.get(), k, buf, "read /particles/all/position/value");
  for (std::size_t i = 0; i < n; ++i) {
    out.x[i] = buf[2 * i];
    out.y[i] = buf[2 * i + 1];
  }
  m.read_slab(m.velocity.get(), k, buf, "read /particles/all/velocity/value");
  for (std::size_t i = 0; i < n; ++i) {
    out.vx[i] = buf[2 * i];
    out.vy[i] = buf[2 * i + 1];
  }
  out.time = m.read_element<double>(m.time.get(), H5T_NATIVE_DOUBLE, k,
                                    "read /particles/all/position/time");
  out.length = m.header.length;
  out.width = m.header.width;
  // Every centre inside the box (x in [0, L), y in [0, W]), every velocity and the time finite:
  // what the engine wrote; anything else is damage the checksums did not catch.
  if (!std::isfinite(out.time))
    m.site.fail_plain(
        fmt::format("/particles/all/position/time holds {} at frame {}: the file "
                    "is damaged",
                    out.time, k));
  const double L = m.header.length, W = m.header.width;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(out.x[i] >= 0 && out.x[i] <= L && out.y[i] >= 0 && out.y[i] <= W))
      m.site.fail_plain(fmt::format(
          "/particles/all/position/value: frame {} puts disk {} at ({}, {}), outside the {:g} x "
          "{:g} box: the file is damaged",
          k, i, out.x[i], out.y[i], L, W));
    if (!(std::fabs(out.vx[i]) <= kLargestValue && std::fabs(out.vy[i]) <= kLargestValue))
      m.site.fail_plain(fmt::format(
          "/particles/all/velocity/value: frame {} gives disk {} the velocity ({}, {}): the file "
          "is damaged",
          k, i, out.vx[i], out.vy[i]));
  }
  return m.read_element<std::int64_t>(m.step.get(), H5T_NATIVE_INT64, k,
                                      "read /particles/all/position/step");
}

bool H5mdReader::has_images() const {
  return bool(impl_->image);
}

void H5mdReader::read_images(std::size_t k, std::vector<std::int32_t>& image_x,
                             std::vector<std::int32_t>& image_y) const {
  const Impl& m = *impl_;
  if (!m.image) m.site.fail_plain("the trajectory has no /particles/all/image");
  if (k >= m.frames)
    m.site.fail_plain("no frame " + std::to_string(k) + " (the file holds " +
                      std::to_string(m.frames) + ")");
  const char* what = "read /particles/all/image/value";
  h5::Dataspace file_space(m.site(H5Dget_space(m.image.get()), what));
  const hsize_t start[3] = {k, 0, 0}, count[3] = {1, m.particles, 2};
  m.site(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, count, nullptr),
         what);
  h5::Dataspace mem(m.site(H5Screate_simple(3, count, nullptr), what));
  std::vector<std::int32_t> buf(2 * m.particles);
  m.site(H5Dread(m.image.get(), H5T_NATIVE_INT32, mem.get(), file_space.get(), H5P_DEFAULT,
                 buf.data()),
         what);
  image_x.resize(m.particles);
  image_y.resize(m.particles);
  for (std::size_t i = 0; i < m.particles; ++i) {
    image_x[i] = buf[2 * i];
    image_y[i] = buf[2 * i + 1];
  }
}

std::optional<H5mdParameters> H5mdReader::parameters() const {
  return impl_->read_parameters();
}

}  // namespace gpf
