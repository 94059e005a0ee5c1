// H5MD files: what the writer stores comes back bit for bit through the reader, the layout is
// H5MD 1.1 as seen through the raw HDF5 C API, h5dump and h5py accept the file, and every kind of
// bad file is refused with one message that names it.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "h5md/h5md_file.hpp"
#include "h5md/h5md_reader.hpp"

namespace gpf {
namespace {

namespace fs = std::filesystem;

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Exact equality including the sign of zero: the file must not round anything.
void expect_bits(const std::vector<double>& got, const std::vector<double>& want,
                 const std::string& what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  for (std::size_t i = 0; i < got.size(); ++i)
    EXPECT_EQ(std::bit_cast<std::uint64_t>(got[i]), std::bit_cast<std::uint64_t>(want[i]))
        << what << "[" << i << "]: " << got[i] << " vs " << want[i];
}

void expect_contains(const std::string& message, const std::vector<std::string>& parts) {
  for (const auto& p : parts) EXPECT_NE(message.find(p), std::string::npos) << message;
}

constexpr int kDisks = 7;

// Values that do not survive a round trip through float or text: thirds, tiny and huge numbers.
Snapshot frame(int k) {
  Snapshot s;
  s.time = 0.1 * k + 1.0 / 3.0;
  s.length = 48.5;
  s.width = 31;
  for (int i = 0; i < kDisks; ++i) {
    s.x.push_back(std::nextafter(1.0 / 3.0 + i + k, 100.0));
    s.y.push_back(0.5 + i * 29.0 / kDisks + 1e-13 * k);
    s.vx.push_back(std::sqrt(2.0) * (i - k) + 1e-300);
    s.vy.push_back(i == 0 ? -0.0 : -std::exp(i * 7.0) / (k + 1));
  }
  return s;
}

// Image counts of frame k along x (sign 1) or y (sign -1): different for every disk and frame,
// with both signs and a count beyond 16 bits.
std::vector<std::int32_t> images(int k, int sign) {
  std::vector<std::int32_t> v(kDisks);
  for (int i = 0; i < kDisks; ++i) v[i] = sign * (i - 3) * (k + 1) * (i == 6 ? 100000 : 1);
  return v;
}

H5mdHeader header(BoundaryY boundary = BoundaryY::walls) {
  H5mdHeader h;
  h.author = "Test Author";
  h.author_email = "test@example.org";
  h.creator_version = "0.1.0";
  h.scales = {31, std::sqrt(31.0), 31, true};
  h.length = 48.5;
  h.width = 31;
  h.boundary_y = boundary;
  return h;
}

const std::vector<Observable> kObservables = {
    {"summary/temperature", {}, {1.0 / 7.0}, "m d+2 tau-2", "granular temperature, time average"},
    {"profiles/y", {4}, {0.5, 1.5, 2.5, 3.5}, "d", "bin centres"},
    {"profiles/velocity",
     {4, 2},
     {1.0 / 3, 0, 2.0 / 3, -0.0, 1e-310, 1, 4.0 / 3, 1e150},
     "d tau-1",
     "U_x and U_y per bin"},
};

constexpr int kLongSeries = 5000;  // more than one block of buffered samples

class H5md : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("gpf-test-h5-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A complete file with everything the writer can store.
  fs::path write_full(const std::string& name, H5mdOptions options = {},
                      BoundaryY boundary = BoundaryY::walls) {
    const fs::path path = dir_ / name;
    H5mdWriter w(path, header(boundary), options);
    for (int k = 0; k < 3; ++k)
      w.append_frame(100 * k, frame(k).time, frame(k), images(k, 1), images(k, -1));
    w.describe_observable("kinetic_energy", "m d+2 tau-2", "total kinetic energy");
    for (int i = 0; i < kLongSeries; ++i)
      w.append_observable("kinetic_energy", i, 0.5 * i, 1.0 / (i + 3));
    for (int i = 0; i < 3; ++i) w.append_observable("collisions/per_particle", 10 * i, i, i * 1.5);
    w.write(kObservables);
    w.write_parameters("name = \"test\"\n[system]\nparticles = 7\n", "gpf run scenes/test.toml", 42,
                       "0.1.0", "0123456789ab");
    w.close();
    return path;
  }

  fs::path dir_;
};

TEST_F(H5md, RoundTripIsBitIdentical) {
  const fs::path path = write_full("run.h5");
  EXPECT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path.string() + ".partial"));

  H5mdReader r(path);
  const H5mdHeader& h = r.header();
  EXPECT_EQ(h.author, "Test Author");
  EXPECT_EQ(h.author_email, "test@example.org");
  EXPECT_EQ(h.creator_version, "0.1.0");
  EXPECT_EQ(h.length, 48.5);
  EXPECT_EQ(h.width, 31);
  EXPECT_EQ(h.boundary_y, BoundaryY::walls);
  EXPECT_EQ(h.scales.width, 31);
  EXPECT_EQ(h.scales.velocity, std::sqrt(31.0));
  EXPECT_EQ(h.scales.temperature, 31);
  EXPECT_TRUE(h.scales.gravity);

  ASSERT_EQ(r.frames(), 3u);
  EXPECT_EQ(r.particles(), static_cast<std::size_t>(kDisks));
  for (int k = 0; k < 3; ++k) {
    Snapshot s;
    EXPECT_EQ(r.read_frame(k, s), 100 * k);
    const Snapshot want = frame(k);
    EXPECT_EQ(std::bit_cast<std::uint64_t>(s.time), std::bit_cast<std::uint64_t>(want.time));
    EXPECT_EQ(s.length, 48.5);
    EXPECT_EQ(s.width, 31);
    expect_bits(s.x, want.x, "x");
    expect_bits(s.y, want.y, "y");
    expect_bits(s.vx, want.vx, "vx");
    expect_bits(s.vy, want.vy, "vy");
  }
  ASSERT_TRUE(r.has_images());
  for (int k = 0; k < 3; ++k) {
    std::vector<std::int32_t> ix, iy;
    r.read_images(k, ix, iy);
    EXPECT_EQ(ix, images(k, 1)) << "frame " << k;
    EXPECT_EQ(iy, images(k, -1)) << "frame " << k;
  }

  EXPECT_EQ(r.observables(),
            (std::vector<std::string>{"profiles/velocity", "profiles/y", "summary/temperature"}));
  for (const Observable& want : kObservables) {
    const Observable got = r.read(want.path);
    EXPECT_EQ(got.path, want.path);
    EXPECT_EQ(got.shape, want.shape) << want.path;
    EXPECT_EQ(got.unit, want.unit);
    EXPECT_EQ(got.description, want.description);
    expect_bits(got.values, want.values, want.path);
  }

  EXPECT_EQ(r.series(), (std::vector<std::string>{"collisions/per_particle", "kinetic_energy"}));
  const StoredSeries e = r.read_series("kinetic_energy");
  ASSERT_EQ(e.value.size(), static_cast<std::size_t>(kLongSeries));
  ASSERT_EQ(e.step.size(), e.value.size());
  ASSERT_EQ(e.time.size(), e.value.size());
  for (int i = 0; i < kLongSeries; ++i) {
    ASSERT_EQ(e.step[i], i);
    ASSERT_EQ(e.time[i], 0.5 * i);
    ASSERT_EQ(std::bit_cast<std::uint64_t>(e.value[i]),
              std::bit_cast<std::uint64_t>(1.0 / (i + 3)));
  }
  EXPECT_EQ(e.unit, "m d+2 tau-2");
  EXPECT_EQ(e.description, "total kinetic energy");
  const StoredSeries c = r.read_series("collisions/per_particle");
  EXPECT_EQ(c.step, (std::vector<std::int64_t>{0, 10, 20}));
  EXPECT_EQ(c.value, (std::vector<double>{0, 1.5, 3}));
  EXPECT_EQ(c.unit, "");

  const auto p = r.parameters();
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(p->scene, "name = \"test\"\n[system]\nparticles = 7\n");
  EXPECT_EQ(p->command_line, "gpf run scenes/test.toml");
  EXPECT_EQ(p->seed, 42u);
  EXPECT_EQ(p->version, "0.1.0");
}

// Raw HDF5 C API helpers for the layout test; each asserts success.
std::vector<int> int_attribute(hid_t loc, const char* object, const char* name) {
  const hid_t a = H5Aopen_by_name(loc, object, name, H5P_DEFAULT, H5P_DEFAULT);
  EXPECT_GE(a, 0) << object << " " << name;
  const hid_t space = H5Aget_space(a);
  std::vector<int> v(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)));
  EXPECT_GE(H5Aread(a, H5T_NATIVE_INT, v.data()), 0);
  H5Sclose(space);
  H5Aclose(a);
  return v;
}

// Variable-length ASCII string attribute of scalar dataspace, as the H5MD units module has
// `unit` and `system` (fails the test otherwise).
std::string vl_string_attribute(hid_t loc, const char* object, const char* name) {
  const hid_t a = H5Aopen_by_name(loc, object, name, H5P_DEFAULT, H5P_DEFAULT);
  EXPECT_GE(a, 0) << object << " " << name;
  const hid_t type = H5Aget_type(a);
  EXPECT_EQ(H5Tget_class(type), H5T_STRING);
  EXPECT_GT(H5Tis_variable_str(type), 0) << object << " " << name << " is fixed-length";
  EXPECT_EQ(H5Tget_cset(type), H5T_CSET_ASCII) << object << " " << name;
  const hid_t space = H5Aget_space(a);
  EXPECT_EQ(H5Sget_simple_extent_type(space), H5S_SCALAR) << object << " " << name;
  const hid_t mem = H5Tcopy(H5T_C_S1);
  H5Tset_size(mem, H5T_VARIABLE);
  char* p = nullptr;
  EXPECT_GE(H5Aread(a, mem, &p), 0);
  std::string out = p ? p : "";
  H5Dvlen_reclaim(mem, space, H5P_DEFAULT, &p);
  H5Tclose(mem);
  H5Sclose(space);
  H5Tclose(type);
  H5Aclose(a);
  return out;
}

// Fixed-length string attribute (fails the test if it is variable-length).
std::vector<std::string> fixed_string_attribute(hid_t loc, const char* object, const char* name) {
  const hid_t a = H5Aopen_by_name(loc, object, name, H5P_DEFAULT, H5P_DEFAULT);
  EXPECT_GE(a, 0) << object << " " << name;
  const hid_t type = H5Aget_type(a);
  EXPECT_EQ(H5Tget_class(type), H5T_STRING);
  EXPECT_EQ(H5Tis_variable_str(type), 0) << object << " " << name << " is variable-length";
  const std::size_t size = H5Tget_size(type);
  const hid_t space = H5Aget_space(a);
  const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(space));
  std::vector<char> buf(size * n);
  EXPECT_GE(H5Aread(a, type, buf.data()), 0);
  std::vector<std::string> out;
  for (std::size_t i = 0; i < n; ++i) out.emplace_back(buf.data() + i * size);  // NUL-terminated
  H5Sclose(space);
  H5Tclose(type);
  H5Aclose(a);
  return out;
}

TEST_F(H5md, LayoutFollowsH5md11) {
  const fs::path path = write_full("layout.h5");
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);

  EXPECT_EQ(int_attribute(f, "/h5md", "version"), (std::vector<int>{1, 1}));
  // gpf's complete mark lives in /parameters, whose layout H5MD leaves to the program.
  EXPECT_EQ(int_attribute(f, "/parameters", "complete"), (std::vector<int>{1}));
  EXPECT_EQ(H5Aexists_by_name(f, "/h5md", "complete", H5P_DEFAULT), 0);
  // The units module, declared, with gpf's unit system.
  EXPECT_EQ(int_attribute(f, "/h5md/modules/units", "version"), (std::vector<int>{1, 0}));
  EXPECT_EQ(vl_string_attribute(f, "/h5md/modules/units", "system"), "gpf");
  EXPECT_EQ(fixed_string_attribute(f, "/h5md/author", "name"),
            (std::vector<std::string>{"Test Author"}));
  EXPECT_EQ(fixed_string_attribute(f, "/h5md/creator", "name"), (std::vector<std::string>{"gpf"}));
  EXPECT_EQ(fixed_string_attribute(f, "/h5md/creator", "version"),
            (std::vector<std::string>{"0.1.0"}));
  EXPECT_EQ(int_attribute(f, "/particles/all/box", "dimension"), (std::vector<int>{2}));
  EXPECT_EQ(fixed_string_attribute(f, "/particles/all/box", "boundary"),
            (std::vector<std::string>{"periodic", "none"}));

  // Trajectory: (frames, N, 2), chunked, first dimension unlimited, no filter by default.
  const hid_t pos = H5Dopen2(f, "/particles/all/position/value", H5P_DEFAULT);
  ASSERT_GE(pos, 0);
  const hid_t space = H5Dget_space(pos);
  ASSERT_EQ(H5Sget_simple_extent_ndims(space), 3);
  hsize_t dims[3], maxdims[3];
  H5Sget_simple_extent_dims(space, dims, maxdims);
  EXPECT_EQ(dims[0], 3u);
  EXPECT_EQ(dims[1], static_cast<hsize_t>(kDisks));
  EXPECT_EQ(dims[2], 2u);
  EXPECT_EQ(maxdims[0], H5S_UNLIMITED);
  const hid_t dcpl = H5Dget_create_plist(pos);
  EXPECT_EQ(H5Pget_layout(dcpl), H5D_CHUNKED);
  // Fletcher32 only: every chunk checksummed, read back verified.
  ASSERT_EQ(H5Pget_nfilters(dcpl), 1);
  unsigned flags = 0;
  std::size_t n = 0;
  EXPECT_EQ(H5Pget_filter2(dcpl, 0, &flags, &n, nullptr, 0, nullptr, nullptr),
            H5Z_FILTER_FLETCHER32);
  const hid_t type = H5Dget_type(pos);
  EXPECT_GT(H5Tequal(type, H5T_IEEE_F64LE), 0);
  EXPECT_EQ(vl_string_attribute(pos, ".", "unit"), "d");
  H5Tclose(type);
  H5Pclose(dcpl);
  H5Sclose(space);
  H5Dclose(pos);

  // step is int64, time double, both 1-D and extendible; velocity shares them.
  for (const char* name : {"/particles/all/position/step", "/particles/all/velocity/step"}) {
    const hid_t d = H5Dopen2(f, name, H5P_DEFAULT);
    ASSERT_GE(d, 0) << name;
    const hid_t t = H5Dget_type(d);
    EXPECT_GT(H5Tequal(t, H5T_STD_I64LE), 0) << name;
    const hid_t s = H5Dget_space(d);
    hsize_t n, max;
    ASSERT_EQ(H5Sget_simple_extent_ndims(s), 1);
    H5Sget_simple_extent_dims(s, &n, &max);
    EXPECT_EQ(n, 3u);
    EXPECT_EQ(max, H5S_UNLIMITED);
    H5Sclose(s);
    H5Tclose(t);
    H5Dclose(d);
  }
  const hid_t time = H5Dopen2(f, "/particles/all/velocity/time", H5P_DEFAULT);
  const hid_t time_type = H5Dget_type(time);
  EXPECT_GT(H5Tequal(time_type, H5T_IEEE_F64LE), 0);
  EXPECT_EQ(vl_string_attribute(time, ".", "unit"), "tau");
  H5Tclose(time_type);
  H5Dclose(time);

  // A scalar observable is a 0-D dataset; results carry unit and description.
  const hid_t t = H5Dopen2(f, "/observables/summary/temperature", H5P_DEFAULT);
  ASSERT_GE(t, 0);
  const hid_t ts = H5Dget_space(t);
  EXPECT_EQ(H5Sget_simple_extent_type(ts), H5S_SCALAR);
  EXPECT_EQ(vl_string_attribute(t, ".", "unit"), "m d+2 tau-2");
  H5Sclose(ts);
  H5Dclose(t);

  // Paper scales on /observables.
  for (const char* name : {"W", "velocity_scale", "temperature_scale"})
    EXPECT_GT(H5Aexists_by_name(f, "/observables", name, H5P_DEFAULT), 0) << name;
  EXPECT_EQ(vl_string_attribute(f, "/observables", "velocity_scale_unit"), "d tau-1");
  EXPECT_EQ(vl_string_attribute(f, "/observables", "temperature_scale_unit"), "m d+2 tau-2");
  EXPECT_GT(H5Lexists(f, "/parameters/scene", H5P_DEFAULT), 0);
  H5Fclose(f);
}

// Every dataset that holds more than one value is chunked with HDF5's Fletcher32 checksum (the
// scalars cannot be chunked), so that damaged data is found when it is read.
TEST_F(H5md, EveryDatasetButTheScalarsIsChecksummed) {
  const fs::path path = write_full("sums.h5");
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  struct Seen {
    int checked = 0;
    std::vector<std::string> unchecked;
  } seen;
  auto visit = [](hid_t root, const char* name, const H5O_info_t* info, void* data) -> herr_t {
    if (info->type != H5O_TYPE_DATASET) return 0;
    auto& s = *static_cast<Seen*>(data);
    const hid_t d = H5Dopen2(root, name, H5P_DEFAULT);
    const hid_t space = H5Dget_space(d);
    const bool scalar = H5Sget_simple_extent_ndims(space) == 0;
    const hid_t dcpl = H5Dget_create_plist(d);
    const bool sum = H5Pget_layout(dcpl) == H5D_CHUNKED &&
                     H5Pget_filter_by_id2(dcpl, H5Z_FILTER_FLETCHER32, nullptr, nullptr, nullptr, 0,
                                          nullptr, nullptr) >= 0;
    if (sum) ++s.checked;
    if (!sum && !scalar) s.unchecked.push_back(name);
    H5Pclose(dcpl);
    H5Sclose(space);
    H5Dclose(d);
    return 0;
  };
  H5Ovisit(f, H5_INDEX_NAME, H5_ITER_INC, visit, &seen);
  H5Fclose(f);
  EXPECT_GT(seen.checked, 10);
  EXPECT_TRUE(seen.unchecked.empty()) << seen.unchecked.front();
}

TEST_F(H5md, DamagedDataIsRefusedWithTheDatasetsName) {
  const fs::path path = write_full("flip.h5");
  // The first chunk of U_x and U_y: flip one bit in it.
  haddr_t address = HADDR_UNDEF;
  {
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    const hid_t d = H5Dopen2(f, "/observables/profiles/velocity", H5P_DEFAULT);
    const hid_t space = H5Dget_space(d);
    hsize_t offset[2], size = 0;
    unsigned mask = 0;
    H5Dget_chunk_info(d, space, 0, offset, &mask, &address, &size);
    H5Sclose(space);
    H5Dclose(d);
    H5Fclose(f);
  }
  ASSERT_NE(address, HADDR_UNDEF);
  {
    std::fstream io(path, std::ios::in | std::ios::out | std::ios::binary);
    io.seekg(std::streamoff(address + 9));
    char c = 0;
    io.read(&c, 1);
    c = char(c ^ 4);
    io.seekp(std::streamoff(address + 9));
    io.write(&c, 1);
  }
  const H5mdReader r(path);  // the structure is intact
  try {
    r.read("profiles/velocity");
    ADD_FAILURE() << "a flipped bit went unnoticed";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("read /observables/profiles/velocity"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("checksum does not match: the file is damaged"),
              std::string::npos)
        << e.what();
  }
  EXPECT_NO_THROW(r.read("profiles/y"));
}

TEST_F(H5md, PeriodicBoxAndGzipOption) {
  H5mdOptions options;
  options.gzip_level = 4;
  const fs::path path = write_full("gzip.h5", options, BoundaryY::periodic);
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  EXPECT_EQ(fixed_string_attribute(f, "/particles/all/box", "boundary"),
            (std::vector<std::string>{"periodic", "periodic"}));
  const hid_t pos = H5Dopen2(f, "/particles/all/position/value", H5P_DEFAULT);
  const hid_t dcpl = H5Dget_create_plist(pos);
  EXPECT_EQ(H5Pget_nfilters(dcpl), 3);  // shuffle + deflate, then Fletcher32
  H5Pclose(dcpl);
  H5Dclose(pos);
  H5Fclose(f);

  H5mdReader r(path);
  EXPECT_EQ(r.header().boundary_y, BoundaryY::periodic);
  Snapshot s;
  r.read_frame(2, s);
  expect_bits(s.vy, frame(2).vy, "vy");
}

TEST_F(H5md, H5dumpAcceptsTheFile) {
  if (std::system("h5dump --version >/dev/null 2>&1") != 0) GTEST_SKIP() << "h5dump not found";
  const fs::path path = write_full("dump.h5");
  const fs::path out = dir_ / "dump.txt";
  const std::string cmd = "h5dump -H '" + path.string() + "' >'" + out.string() + "' 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << read_text(out);
  const std::string text = read_text(out);
  expect_contains(
      text, {"GROUP \"h5md\"", "ATTRIBUTE \"version\"", "GROUP \"particles\"", "DATASET \"value\"",
             "H5S_UNLIMITED", "GROUP \"observables\"", "GROUP \"parameters\""});
  EXPECT_EQ(text.find("error"), std::string::npos) << text;
}

// The interpreter that has h5py: Debian's python3-h5py goes with /usr/bin/python3, which may not
// be the first python3 on PATH.
std::string python_with_h5py() {
  for (const char* py : {"python3", "/usr/bin/python3"}) {
    const std::string cmd = std::string(py) + " -c 'import h5py' >/dev/null 2>&1";
    if (std::system(cmd.c_str()) == 0) return py;
  }
  return "";
}

TEST_F(H5md, H5pyReadsTheFile) {
  const std::string py = python_with_h5py();
  if (py.empty()) GTEST_SKIP() << "h5py not installed (apt-get install python3-h5py)";
  const fs::path path = write_full("py.h5");
  const fs::path script = dir_ / "read.py", out = dir_ / "py.txt";
  // Reads as docs/file-format.md's example does, on this test's own file (written with a
  // trajectory and the observables named here).
  std::ofstream(script) << "import h5py, sys\n"
                           "with h5py.File(sys.argv[1], 'r') as f:\n"
                           "    print(list(f['h5md'].attrs['version']), "
                           "f['h5md/creator'].attrs['name'].decode())\n"
                           "    print(f['particles/all/position/value'].shape, "
                           "f['observables/summary/temperature'][()])\n"
                           "    print(f['observables/profiles/velocity'].attrs['unit'])\n";
  const std::string cmd =
      py + " '" + script.string() + "' '" + path.string() + "' >'" + out.string() + "' 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << read_text(out);
  EXPECT_EQ(read_text(out), "[1, 1] gpf\n(3, 7, 2) 0.14285714285714285\nd tau-1\n");
}

// The message of the std::runtime_error that opening must throw.
std::string open_error(const fs::path& path) {
  try {
    H5mdReader r(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no error opening " << path;
  return "";
}

TEST_F(H5md, RefusesMissingFile) {
  const fs::path path = dir_ / "absent.h5";
  expect_contains(open_error(path), {path.string(), "no such file"});
}

TEST_F(H5md, RefusesNonHdf5File) {
  const fs::path path = dir_ / "text.h5";
  std::ofstream(path) << "this is not HDF5\n";
  expect_contains(open_error(path), {path.string(), "not an HDF5 file"});
}

TEST_F(H5md, RefusesTruncatedFile) {
  const fs::path good = write_full("good.h5");
  const fs::path cut = dir_ / "cut.h5";
  fs::copy_file(good, cut);
  fs::resize_file(cut, fs::file_size(good) / 2);
  const std::string message = open_error(cut);
  expect_contains(message, {cut.string(), "truncated"});
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
}

TEST_F(H5md, RefusesHdf5WithoutH5md) {
  const fs::path path = dir_ / "plain.h5";
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  H5Fclose(f);
  expect_contains(open_error(path), {path.string(), "not an H5MD file", "/h5md"});
}

TEST_F(H5md, RefusesOtherCreator) {
  const fs::path path = write_full("foreign.h5");
  // Rewrite /h5md/creator name as another program would have written it.
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  ASSERT_GE(H5Adelete_by_name(f, "/h5md/creator", "name", H5P_DEFAULT), 0);
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, 7);
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate_by_name(f, "/h5md/creator", "name", type, space, H5P_DEFAULT,
                                    H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(H5Awrite(a, type, "lammps"), 0);
  H5Aclose(a);
  H5Sclose(space);
  H5Tclose(type);
  H5Fclose(f);
  expect_contains(open_error(path), {path.string(), "'lammps'", "not by gpf"});
}

TEST_F(H5md, AbandonedWriterLeavesOnlyAPartialFile) {
  const fs::path path = dir_ / "abandoned.h5";
  fs::path partial;
  {
    H5mdWriter w(path, header());
    partial = w.partial_path();
    w.append_frame(0, 0, frame(0));
    w.append_observable("energy", 0, 0, 1);
    // destroyed without close(), as when a run throws
  }
  EXPECT_FALSE(fs::exists(path));
  ASSERT_TRUE(fs::exists(partial));
  EXPECT_EQ(partial.string(), path.string() + ".partial");
  // Even opened by its .partial name it is not mistaken for a result.
  expect_contains(open_error(partial), {partial.string(), "incomplete"});
}

// Files of earlier gpf builds carry the complete mark on /h5md instead of /parameters: still
// results, still refused when the mark is 0.
TEST_F(H5md, EarlierFilesWithTheMarkOnH5mdAreRead) {
  const fs::path path = write_full("earlier.h5");
  const auto move_mark = [&](int value) {
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    if (H5Aexists_by_name(f, "/parameters", "complete", H5P_DEFAULT) > 0) {
      ASSERT_GE(H5Adelete_by_name(f, "/parameters", "complete", H5P_DEFAULT), 0);
    }
    if (H5Aexists_by_name(f, "/h5md", "complete", H5P_DEFAULT) > 0) {
      ASSERT_GE(H5Adelete_by_name(f, "/h5md", "complete", H5P_DEFAULT), 0);
    }
    const hid_t space = H5Screate(H5S_SCALAR);
    const hid_t a = H5Acreate_by_name(f, "/h5md", "complete", H5T_NATIVE_INT, space, H5P_DEFAULT,
                                      H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(H5Awrite(a, H5T_NATIVE_INT, &value), 0);
    H5Aclose(a);
    H5Sclose(space);
    H5Fclose(f);
  };
  move_mark(1);
  EXPECT_EQ(H5mdReader(path).frames(), 3u);
  move_mark(0);
  expect_contains(open_error(path), {path.string(), "incomplete"});
}

TEST_F(H5md, HdfErrorsNameFileAndObject) {
  const fs::path path = dir_ / "twice.h5";
  H5mdWriter w(path, header());
  w.write({kObservables[0]});
  try {
    w.write({kObservables[0]});
    FAIL() << "writing the same observable twice must fail";
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    expect_contains(message, {w.partial_path().string(), "/observables/summary/temperature"});
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }

  const fs::path nowhere = dir_ / "no-such-dir" / "x.h5";
  try {
    H5mdWriter bad(nowhere, header());
    FAIL() << "creating a file in a missing directory must fail";
  } catch (const std::runtime_error& e) {
    expect_contains(e.what(), {nowhere.string() + ".partial", "cannot create"});
  }
}

TEST_F(H5md, RejectsMisuse) {
  const fs::path path = dir_ / "misuse.h5";
  H5mdWriter w(path, header());
  Observable bad{"profiles/x", {3}, {1, 2}, "d", ""};
  EXPECT_THROW(w.write({bad}), std::invalid_argument);
  bad = {"/absolute", {}, {1}, "d", ""};
  EXPECT_THROW(w.write({bad}), std::invalid_argument);
  EXPECT_THROW(w.append_frame(0, 0, frame(0), std::vector<std::int32_t>(3), images(0, -1)),
               std::invalid_argument);
  w.append_frame(0, 0, frame(0));
  Snapshot fewer = frame(1);
  fewer.x.pop_back();
  fewer.y.pop_back();
  fewer.vx.pop_back();
  fewer.vy.pop_back();
  EXPECT_THROW(w.append_frame(1, 1, fewer), std::invalid_argument);
  // A trajectory begun without image counts takes no frame with them.
  EXPECT_THROW(w.append_frame(1, 1, frame(1), images(1, 1), images(1, -1)), std::invalid_argument);
  w.close();
  EXPECT_TRUE(fs::exists(path));
  EXPECT_THROW(w.append_frame(2, 2, frame(2)), std::logic_error);
  EXPECT_THROW(w.close(), std::logic_error);

  // A file with a frame but no results is still valid; it has no image counts to read.
  H5mdReader r(path);
  EXPECT_EQ(r.frames(), 1u);
  EXPECT_FALSE(r.has_images());
  std::vector<std::int32_t> ix, iy;
  EXPECT_THROW(r.read_images(0, ix, iy), std::runtime_error);
  EXPECT_TRUE(r.observables().empty());
  EXPECT_FALSE(r.parameters().has_value());
  Snapshot s;
  expect_contains(
      [&] {
        try {
          r.read_frame(5, s);
        } catch (const std::runtime_error& e) {
          return std::string(e.what());
        }
        return std::string();
      }(),
      {path.string(), "no frame 5"});
  EXPECT_THROW(r.read("nope"), std::runtime_error);
}

// A time-dependent 2-D field, as the density waves are stored, with attributes on its group.
TEST_F(H5md, FieldRoundTripWithGroupAttributes) {
  const fs::path path = dir_ / "field.h5";
  constexpr std::size_t kRows = 150, kColumns = 7, kWide = 40000;  // > 2 chunks of 64 rows
  std::vector<std::int64_t> step(kRows);
  std::vector<double> time(kRows), value(kRows * kColumns);
  for (std::size_t r = 0; r < kRows; ++r) {
    step[r] = 3 + std::int64_t(r);
    time[r] = 0.1 * r + 1.0 / 3.0;
    for (std::size_t c = 0; c < kColumns; ++c)
      value[r * kColumns + c] = std::nextafter(1.0 / (r + c + 1), 2.0) * (c == 2 ? -1 : 1);
  }
  std::vector<double> wide(2 * kWide);
  for (std::size_t i = 0; i < wide.size(); ++i) wide[i] = std::sqrt(double(i));
  const std::vector<std::int64_t> wide_step{0, 1};
  const std::vector<double> wide_time{0, 0.5};
  const std::vector<H5mdAttribute> attributes = {{"bins", std::pair<int, int>{1, 18}},
                                                 {"column_width", 1.0},
                                                 {"dx", 507.0 / 508},
                                                 {"sample_every", 0.1},
                                                 {"sample_every_automatic", 1},
                                                 {"rows_dropped", std::int64_t(5000000000)},
                                                 {"frame", std::string("comoving")}};
  {
    H5mdWriter w(path, header());
    w.write_attributes("waves/band_0", attributes);  // before the field: the group is made here
    w.write_field("waves/band_0/nu", step, time, value, kColumns, "1", "area fraction");
    w.write_field("waves/band_0/wide", wide_step, wide_time, wide, kWide, "1", "wide rows");
    w.write_field("waves/empty", {}, {}, {}, 3, "1", "no rows");
    w.write_attributes("waves", {{"bands", 1}});  // after: the group exists already
    w.append_observable("kinetic_energy", 0, 0, 1);
    EXPECT_THROW(w.write_field("bad", step, time, value, kColumns + 1, "1", ""),
                 std::invalid_argument);
    EXPECT_THROW(w.write_field("/absolute", step, time, value, kColumns, "1", ""),
                 std::invalid_argument);
    EXPECT_THROW(w.write_field("bad", step, time, value, 0, "1", ""), std::invalid_argument);
    w.close();
  }

  H5mdReader r(path);
  EXPECT_EQ(r.fields(),
            (std::vector<std::string>{"waves/band_0/nu", "waves/band_0/wide", "waves/empty"}));
  EXPECT_EQ(r.series(), (std::vector<std::string>{"kinetic_energy"}));  // fields are not series
  const TimeField f = r.read_field("waves/band_0/nu");
  EXPECT_EQ(f.rows, kRows);
  EXPECT_EQ(f.columns, kColumns);
  EXPECT_EQ(f.step, step);
  expect_bits(f.time, time, "time");
  expect_bits(f.value, value, "value");
  EXPECT_EQ(f.unit, "1");
  EXPECT_EQ(f.description, "area fraction");
  const TimeField w = r.read_field("waves/band_0/wide");
  EXPECT_EQ(w.columns, kWide);
  expect_bits(w.value, wide, "wide");
  const TimeField e = r.read_field("waves/empty");
  EXPECT_EQ(e.rows, 0u);
  EXPECT_EQ(e.columns, 3u);
  EXPECT_THROW(r.read_field("kinetic_energy"), std::runtime_error);

  const auto a = r.read_attributes("waves/band_0");
  ASSERT_EQ(a.size(), attributes.size());
  using Range = std::pair<int, int>;
  EXPECT_EQ(std::get<Range>(a.at("bins")), (Range{1, 18}));
  EXPECT_EQ(std::get<double>(a.at("column_width")), 1.0);
  EXPECT_EQ(std::get<double>(a.at("dx")), 507.0 / 508);
  EXPECT_EQ(std::get<std::int64_t>(a.at("sample_every_automatic")), 1);  // ints read as int64
  EXPECT_EQ(std::get<std::int64_t>(a.at("rows_dropped")), 5000000000);
  EXPECT_EQ(std::get<std::string>(a.at("frame")), "comoving");
  EXPECT_EQ(std::get<std::int64_t>(r.read_attributes("waves").at("bands")), 1);
  EXPECT_EQ(std::get<double>(r.read_attributes("").at("W")), 31);  // /observables itself

  // The layout: value [rows, columns] float64, unlimited along time, chunks of 64 rows of all
  // columns, or of fewer rows (and columns) when that would pass 1 MiB.
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  const auto layout = [&](const char* name, std::vector<hsize_t> want_chunk) {
    const hid_t d = H5Dopen2(file, name, H5P_DEFAULT);
    ASSERT_GE(d, 0) << name;
    const hid_t type = H5Dget_type(d);
    EXPECT_GT(H5Tequal(type, H5T_IEEE_F64LE), 0) << name;
    const hid_t space = H5Dget_space(d);
    ASSERT_EQ(H5Sget_simple_extent_ndims(space), 2) << name;
    hsize_t dims[2], maxdims[2], chunk[2];
    H5Sget_simple_extent_dims(space, dims, maxdims);
    EXPECT_EQ(maxdims[0], H5S_UNLIMITED) << name;
    EXPECT_EQ(maxdims[1], dims[1]) << name;
    const hid_t dcpl = H5Dget_create_plist(d);
    ASSERT_EQ(H5Pget_chunk(dcpl, 2, chunk), 2) << name;
    EXPECT_EQ(std::vector<hsize_t>(chunk, chunk + 2), want_chunk) << name;
    EXPECT_EQ(vl_string_attribute(d, ".", "unit"), "1");
    H5Pclose(dcpl);
    H5Sclose(space);
    H5Tclose(type);
    H5Dclose(d);
  };
  layout("/observables/waves/band_0/nu/value", {64, kColumns});
  layout("/observables/waves/band_0/wide/value", {3, kWide});  // 3 x 320 kB
  EXPECT_EQ(int_attribute(file, "/observables/waves/band_0", "bins"), (std::vector<int>{1, 18}));
  EXPECT_EQ(vl_string_attribute(file, "/observables/waves/band_0/nu/time", "unit"), "tau");
  H5Fclose(file);
}

}  // namespace
}  // namespace gpf
