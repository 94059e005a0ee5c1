#pragma once
// Error reporting and attribute/string helpers shared by the H5MD writer and reader. Internal to
// src/h5md. Every failure becomes one std::runtime_error "<file>: <what>: <HDF5's reason>", so a
// user learns which file and which object went wrong without HDF5's multi-line stack dump.
#include <hdf5.h>

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "h5md/h5_handle.hpp"

namespace gpf::h5 {

// Switches HDF5's automatic printing of error stacks off, once per process: the same
// information reaches the caller inside the exception instead of on stderr.
void silence_errors();

// HDF5's reason for the last failure: the outermost description with the innermost one in
// parentheses, e.g. "unable to open file (truncated file: eof = 1024, ...)". Empty if none.
std::string error_detail();

// Where errors are reported from: one file.
class Site {
 public:
  explicit Site(std::string file) : file_(std::move(file)) {}
  const std::string& file() const { return file_; }

  // Throws "<file>: <what>" plus HDF5's reason when the error stack holds one.
  [[noreturn]] void fail(std::string_view what) const;
  // Throws "<file>: <what>" without consulting HDF5 (for gpf's own checks).
  [[noreturn]] void fail_plain(std::string_view what) const;

  // HDF5 returns a negative hid_t / herr_t / htri_t on failure.
  template <class T>
  T operator()(T result, std::string_view what) const {
    if (result < 0) fail(what);
    return result;
  }

 private:
  std::string file_;
};

// Fixed-length UTF-8 string type holding `length` bytes plus a terminating NUL (H5MD asks for
// fixed-length strings; the terminator keeps C readers and h5dump happy).
Datatype string_type(const Site& site, std::size_t length);

bool has_attribute(const Site& site, hid_t loc, const char* name);
void write_attribute(const Site& site, hid_t loc, const char* name, int value);
void write_attribute(const Site& site, hid_t loc, const char* name, std::span<const int> values);
void write_attribute(const Site& site, hid_t loc, const char* name, double value);
void write_attribute(const Site& site, hid_t loc, const char* name, std::string_view value);
void write_attribute(const Site& site, hid_t loc, const char* name,
                     const std::vector<std::string>& values);
// A scalar variable-length ASCII string: the type the H5MD units module prescribes for `unit`
// and `system` (every other H5MD string is fixed-length).
void write_vl_ascii_attribute(const Site& site, hid_t loc, const char* name,
                              std::string_view value);

// Readers accept what the writer produces and also what other tools write (variable-length
// strings from h5py, any integer width), converting to the requested C++ type.
std::vector<long long> read_int_attribute(const Site& site, hid_t loc, const char* name);
double read_double_attribute(const Site& site, hid_t loc, const char* name);
std::vector<std::string> read_string_attribute(const Site& site, hid_t loc, const char* name);

// Scalar string dataset (long texts such as a scene file: attributes are limited to 64 KiB), with
// its digest.
void write_string_dataset(const Site& site, hid_t loc, const char* name, std::string_view text);
std::string read_string_dataset(const Site& site, hid_t loc, const char* name);

bool link_exists(hid_t loc, const std::string& path);

// Datasets without a chunk checksum (scalars, strings, small contiguous ones) carry a digest of
// their values instead, in the attribute kDigestAttribute: "fnv1a64:" and 16 hex digits over the
// bytes of the values as the reader gets them (native doubles and 64-bit integers, the text of a
// string). A file that has them says so with kDigestsAttribute = 1 on /parameters.
inline constexpr const char* kDigestAttribute = "gpf_digest";
inline constexpr const char* kDigestsAttribute = "gpf_digests";
std::string digest(std::string_view bytes);
template <class T>
std::string digest_of(std::span<const T> values) {
  return digest(
      std::string_view(reinterpret_cast<const char*>(values.data()), values.size_bytes()));
}
void write_digest(const Site& site, hid_t set, std::string_view digest);
// Throws "<file>: <dataset> is damaged (...)" if set's digest is missing or is not `digest`.
void check_digest(const Site& site, hid_t set, const std::string& dataset, std::string_view digest);

}  // namespace gpf::h5
