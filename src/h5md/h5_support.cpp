#include "h5md/h5_support.hpp"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <functional>
#include <mutex>
#include <stdexcept>

namespace gpf::h5 {

void silence_errors() {
  static std::once_flag once;
  std::call_once(once, [] {
    // First of all HDF5 calls: no clean-up of the library at exit. A file whose close failed
    // (a full disk: its metadata cannot be flushed) stays in HDF5's tables, and HDF5's own exit
    // handler then crashes closing it again (HDF5 1.10); gpf closes every file it opens itself.
    H5dont_atexit();
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  });
}

std::string error_detail() {
  // Walking upward visits the innermost (most specific) entry first.
  std::vector<std::string> descriptions;
  auto collect = [](unsigned, const H5E_error2_t* e, void* data) -> herr_t {
    auto* out = static_cast<std::vector<std::string>*>(data);
    std::string d = e->desc ? e->desc : "";
    if (d.empty()) {
      char buf[256] = {};
      if (H5Eget_msg(e->min_num, nullptr, buf, sizeof buf) > 0) d = buf;
    }
    // A failed system call: HDF5 describes it over several lines (time, descriptor, buffer,
    // sizes); the system's message is what a user needs ("No space left on device").
    if (const auto at = d.find("error message = '"); at != std::string::npos) {
      const auto from = at + 17, to = d.find('\'', from);
      if (to != std::string::npos) d = d.substr(from, to - from);
    }
    for (char& c : d)
      if (c == '\n' || c == '\r') c = ' ';
    if (!d.empty()) out->push_back(std::move(d));
    return 0;
  };
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, collect, &descriptions);
  H5Eclear2(H5E_DEFAULT);
  if (descriptions.empty()) return "";
  if (descriptions.size() == 1) return descriptions.front();
  return descriptions.back() + " (" + descriptions.front() + ")";
}

void Site::fail(std::string_view what) const {
  std::string message = file_ + ": " + std::string(what);
  const std::string detail = error_detail();
  if (!detail.empty()) message += ": " + detail;
  // A Fletcher32 mismatch: say what it means rather than only which filter failed.
  std::string lower = detail;
  for (char& c : lower) c = char(std::tolower(static_cast<unsigned char>(c)));
  if (lower.find("checksum") != std::string::npos || lower.find("fletcher") != std::string::npos ||
      lower.find("filter returned failure") != std::string::npos)
    message += " - the data's checksum does not match: the file is damaged";
  throw std::runtime_error(message);
}

void Site::fail_plain(std::string_view what) const {
  throw std::runtime_error(file_ + ": " + std::string(what));
}

Datatype string_type(const Site& site, std::size_t length) {
  Datatype type(site(H5Tcopy(H5T_C_S1), "copy string type"));
  site(H5Tset_size(type.get(), length + 1), "set string length");
  site(H5Tset_strpad(type.get(), H5T_STR_NULLTERM), "set string padding");
  site(H5Tset_cset(type.get(), H5T_CSET_UTF8), "set string character set");
  return type;
}

bool has_attribute(const Site& site, hid_t loc, const char* name) {
  return site(H5Aexists(loc, name), std::string("look for attribute ") + name) > 0;
}

namespace {

// Creates (replacing an existing one, so that close() can rewrite marks) and writes one
// attribute.
void put_attribute(const Site& site, hid_t loc, const char* name, hid_t file_type, hid_t space,
                   hid_t mem_type, const void* data) {
  const std::string what = std::string("write attribute ") + name;
  if (has_attribute(site, loc, name)) site(H5Adelete(loc, name), what);
  Attribute attr(site(H5Acreate2(loc, name, file_type, space, H5P_DEFAULT, H5P_DEFAULT), what));
  site(H5Awrite(attr.get(), mem_type, data), what);
}

Dataspace scalar_space(const Site& site) {
  return Dataspace(site(H5Screate(H5S_SCALAR), "create scalar dataspace"));
}

Dataspace vector_space(const Site& site, std::size_t n) {
  const hsize_t dims[1] = {n};
  return Dataspace(site(H5Screate_simple(1, dims, nullptr), "create dataspace"));
}

// Reads the strings of an attribute or dataset of the given type and space; `read` performs the
// H5Aread / H5Dread with a memory type.
std::vector<std::string> read_strings(const Site& site, hid_t type, hid_t space,
                                      const std::function<herr_t(hid_t, void*)>& read,
                                      const std::string& what) {
  if (H5Tget_class(type) != H5T_STRING) site.fail_plain(what + ": not a string");
  const hssize_t n = site(H5Sget_simple_extent_npoints(space), what);
  std::vector<std::string> out;
  out.reserve(static_cast<std::size_t>(n));
  if (site(H5Tis_variable_str(type), what) > 0) {
    Datatype mem(site(H5Tcopy(H5T_C_S1), what));
    site(H5Tset_size(mem.get(), H5T_VARIABLE), what);
    site(H5Tset_cset(mem.get(), H5Tget_cset(type)), what);
    std::vector<char*> ptrs(static_cast<std::size_t>(n), nullptr);
    site(read(mem.get(), ptrs.data()), what);
    for (char* p : ptrs) out.emplace_back(p ? p : "");
    H5Dvlen_reclaim(mem.get(), space, H5P_DEFAULT, ptrs.data());
  } else {
    const std::size_t size = H5Tget_size(type);
    std::vector<char> buf(size * static_cast<std::size_t>(n));
    // The file type itself serves as memory type: strings have no byte order to convert.
    site(read(type, buf.data()), what);
    for (hssize_t i = 0; i < n; ++i) {
      const char* p = buf.data() + static_cast<std::size_t>(i) * size;
      out.emplace_back(p, std::find(p, p + size, '\0'));
    }
  }
  return out;
}

}  // namespace

void write_attribute(const Site& site, hid_t loc, const char* name, int value) {
  Dataspace space = scalar_space(site);
  put_attribute(site, loc, name, H5T_NATIVE_INT, space.get(), H5T_NATIVE_INT, &value);
}

void write_attribute(const Site& site, hid_t loc, const char* name, std::span<const int> values) {
  Dataspace space = vector_space(site, values.size());
  put_attribute(site, loc, name, H5T_NATIVE_INT, space.get(), H5T_NATIVE_INT, values.data());
}

void write_attribute(const Site& site, hid_t loc, const char* name, double value) {
  Dataspace space = scalar_space(site);
  put_attribute(site, loc, name, H5T_NATIVE_DOUBLE, space.get(), H5T_NATIVE_DOUBLE, &value);
}

void write_attribute(const Site& site, hid_t loc, const char* name, std::string_view value) {
  Datatype type = string_type(site, value.size());
  Dataspace space = scalar_space(site);
  std::string buf(value);  // NUL-terminated copy of exactly the type's size
  put_attribute(site, loc, name, type.get(), space.get(), type.get(), buf.c_str());
}

void write_vl_ascii_attribute(const Site& site, hid_t loc, const char* name,
                              std::string_view value) {
  const std::string what = std::string("write attribute ") + name;
  Datatype type(site(H5Tcopy(H5T_C_S1), what));
  site(H5Tset_size(type.get(), H5T_VARIABLE), what);
  site(H5Tset_cset(type.get(), H5T_CSET_ASCII), what);
  Dataspace space = scalar_space(site);
  const std::string buf(value);
  const char* p = buf.c_str();
  put_attribute(site, loc, name, type.get(), space.get(), type.get(), &p);
}

void write_attribute(const Site& site, hid_t loc, const char* name,
                     const std::vector<std::string>& values) {
  std::size_t longest = 0;
  for (const auto& v : values) longest = std::max(longest, v.size());
  Datatype type = string_type(site, longest);
  const std::size_t size = longest + 1;
  std::vector<char> buf(size * values.size(), '\0');
  for (std::size_t i = 0; i < values.size(); ++i)
    std::copy(values[i].begin(), values[i].end(), buf.begin() + static_cast<long>(i * size));
  Dataspace space = vector_space(site, values.size());
  put_attribute(site, loc, name, type.get(), space.get(), type.get(), buf.data());
}

std::vector<long long> read_int_attribute(const Site& site, hid_t loc, const char* name) {
  const std::string what = std::string("read attribute ") + name;
  Attribute attr(site(H5Aopen(loc, name, H5P_DEFAULT), what));
  Datatype type(site(H5Aget_type(attr.get()), what));
  if (H5Tget_class(type.get()) != H5T_INTEGER) site.fail_plain(what + ": not an integer");
  Dataspace space(site(H5Aget_space(attr.get()), what));
  const hssize_t n = site(H5Sget_simple_extent_npoints(space.get()), what);
  std::vector<long long> values(static_cast<std::size_t>(n));
  site(H5Aread(attr.get(), H5T_NATIVE_LLONG, values.data()), what);
  return values;
}

double read_double_attribute(const Site& site, hid_t loc, const char* name) {
  const std::string what = std::string("read attribute ") + name;
  Attribute attr(site(H5Aopen(loc, name, H5P_DEFAULT), what));
  Dataspace space(site(H5Aget_space(attr.get()), what));
  if (site(H5Sget_simple_extent_npoints(space.get()), what) != 1)
    site.fail_plain(what + ": not a single number");
  double value = 0;
  site(H5Aread(attr.get(), H5T_NATIVE_DOUBLE, &value), what);
  return value;
}

std::vector<std::string> read_string_attribute(const Site& site, hid_t loc, const char* name) {
  const std::string what = std::string("read attribute ") + name;
  Attribute attr(site(H5Aopen(loc, name, H5P_DEFAULT), what));
  Datatype type(site(H5Aget_type(attr.get()), what));
  Dataspace space(site(H5Aget_space(attr.get()), what));
  const hid_t a = attr.get();
  return read_strings(
      site, type.get(), space.get(), [a](hid_t mem, void* buf) { return H5Aread(a, mem, buf); },
      what);
}

void write_string_dataset(const Site& site, hid_t loc, const char* name, std::string_view text) {
  const std::string what = std::string("write dataset ") + name;
  Datatype type = string_type(site, text.size());
  Dataspace space = scalar_space(site);
  Dataset set(site(
      H5Dcreate2(loc, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), what));
  std::string buf(text);
  site(H5Dwrite(set.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.c_str()), what);
  write_digest(site, set.get(), digest(text));
}

std::string digest(std::string_view bytes) {
  // FNV-1a: cheap, and any change of a byte changes it (what damage and hand edits do).
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ULL;
  }
  char text[32];
  std::snprintf(text, sizeof text, "fnv1a64:%016llx", static_cast<unsigned long long>(h));
  return text;
}

void write_digest(const Site& site, hid_t set, std::string_view digest) {
  write_attribute(site, set, kDigestAttribute, digest);
}

void check_digest(const Site& site, hid_t set, const std::string& dataset,
                  std::string_view expected) {
  if (!has_attribute(site, set, kDigestAttribute))
    site.fail_plain(dataset + " is damaged: it has no " + kDigestAttribute +
                    " attribute, which gpf writes on it");
  const auto stored = read_string_attribute(site, set, kDigestAttribute);
  if (stored.size() != 1 || stored.front() != expected)
    site.fail_plain(dataset + " is damaged: its values do not match their digest " +
                    kDigestAttribute + " (" + (stored.empty() ? "" : stored.front()) +
                    "; they give " + std::string(expected) +
                    "): it was changed after gpf wrote it");
}

std::string read_string_dataset(const Site& site, hid_t loc, const char* name) {
  const std::string what = std::string("read dataset ") + name;
  Dataset set(site(H5Dopen2(loc, name, H5P_DEFAULT), what));
  Datatype type(site(H5Dget_type(set.get()), what));
  Dataspace space(site(H5Dget_space(set.get()), what));
  const hid_t d = set.get();
  auto strings = read_strings(
      site, type.get(), space.get(),
      [d](hid_t mem, void* buf) { return H5Dread(d, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf); },
      what);
  if (strings.size() != 1) site.fail_plain(what + ": not a single string");
  return strings.front();
}

bool link_exists(hid_t loc, const std::string& path) {
  // H5Lexists fails, rather than answering false, when an intermediate group is missing, so test
  // the path one component at a time.
  std::size_t pos = 0;
  while (pos <= path.size()) {
    std::size_t next = path.find('/', pos);
    if (next == std::string::npos) next = path.size();
    const std::string prefix = path.substr(0, next);
    if (!prefix.empty() && prefix != "/") {
      if (H5Lexists(loc, prefix.c_str(), H5P_DEFAULT) <= 0) {
        H5Eclear2(H5E_DEFAULT);
        return false;
      }
    }
    pos = next + 1;
  }
  return true;
}

}  // namespace gpf::h5
