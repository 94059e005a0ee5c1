#pragma once
// Raw binary read/write for accumulator checkpoints. Doubles are stored as their bytes (host
// byte order, little-endian on every machine gpf targets), so a restored state is bit-identical.
#include <cstdint>
#include <cstring>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

namespace gpf::io {

inline void write_u64(std::ostream& out, std::uint64_t v) {
  out.write(reinterpret_cast<const char*>(&v), sizeof v);
}
inline void write_f64(std::ostream& out, double v) {
  out.write(reinterpret_cast<const char*>(&v), sizeof v);
}
inline void write_vector(std::ostream& out, const std::vector<double>& v) {
  write_u64(out, v.size());
  out.write(reinterpret_cast<const char*>(v.data()), std::streamsize(v.size() * sizeof(double)));
}

inline void check(std::istream& in) {
  if (!in) throw std::runtime_error("statistics checkpoint: truncated or unreadable");
}
inline std::uint64_t read_u64(std::istream& in) {
  std::uint64_t v = 0;
  in.read(reinterpret_cast<char*>(&v), sizeof v);
  check(in);
  return v;
}
inline double read_f64(std::istream& in) {
  double v = 0;
  in.read(reinterpret_cast<char*>(&v), sizeof v);
  check(in);
  return v;
}
inline std::vector<double> read_vector(std::istream& in) {
  const std::uint64_t n = read_u64(in);
  if (n > (std::uint64_t(1) << 36)) throw std::runtime_error("statistics checkpoint: corrupt size");
  std::vector<double> v(n);
  in.read(reinterpret_cast<char*>(v.data()), std::streamsize(n * sizeof(double)));
  check(in);
  return v;
}

// An 8-byte tag plus a version number; load refuses anything else.
inline void write_header(std::ostream& out, const char (&magic)[9], std::uint64_t version) {
  out.write(magic, 8);
  write_u64(out, version);
}
inline void read_header(std::istream& in, const char (&magic)[9], std::uint64_t version) {
  char tag[8];
  in.read(tag, 8);
  check(in);
  if (std::memcmp(tag, magic, 8) != 0)
    throw std::runtime_error(std::string("statistics checkpoint: not a ") + magic + " record");
  const std::uint64_t v = read_u64(in);
  if (v != version)
    throw std::runtime_error("statistics checkpoint: version " + std::to_string(v) + ", expected " +
                             std::to_string(version));
}

}  // namespace gpf::io
