#pragma once
// Minimal binary archive for checkpoints: plain values and vectors of plain values, host byte
// order. A checkpoint is read back by the same build only, which is what bit-identical resume
// needs; a truncated or foreign stream is an error, never a half-restored state.
#include <algorithm>
#include <cstdint>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace gpf {

class ArchiveWriter {
 public:
  explicit ArchiveWriter(std::ostream& out) : out_(out) {}
  template <class T>
  void put(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    out_.write(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  template <class T, class A>
  void put(const std::vector<T, A>& values) {
    static_assert(std::is_trivially_copyable_v<T>);
    put(static_cast<std::uint64_t>(values.size()));
    out_.write(reinterpret_cast<const char*>(values.data()),
               static_cast<std::streamsize>(values.size() * sizeof(T)));
  }
  void tag(const char (&name)[9]) { out_.write(name, 8); }
  bool good() const { return out_.good(); }

 private:
  std::ostream& out_;
};

class ArchiveReader {
 public:
  explicit ArchiveReader(std::istream& in) : in_(in) {}
  template <class T>
  void get(T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    read(reinterpret_cast<char*>(&value), sizeof(T));
  }
  template <class T, class A>
  void get(std::vector<T, A>& values, std::uint64_t max_size = ~std::uint64_t(0)) {
    std::uint64_t n = 0;
    get(n);
    // More than the stream still holds is damage, refused before it is allocated; any size the
    // stream does hold is read.
    if (n > std::min(max_size, left()) / sizeof(T))
      throw std::runtime_error("checkpoint: implausible array size");
    values.resize(n);
    read(reinterpret_cast<char*>(values.data()), n * sizeof(T));
  }
  template <class T>
  T value() {
    T v{};
    get(v);
    return v;
  }
  // Checks a section name, so that a stream from another version or program is refused.
  void expect(const char (&name)[9]) {
    char got[8];
    read(got, 8);
    if (std::string(got, 8) != std::string(name, 8))
      throw std::runtime_error("checkpoint: expected section '" + std::string(name, 8) + "'");
  }

 private:
  std::uint64_t left() {
    const std::istream::pos_type here = in_.tellg();
    if (here == std::istream::pos_type(-1)) return ~std::uint64_t(0);  // not seekable
    in_.seekg(0, std::ios::end);
    const std::istream::pos_type end = in_.tellg();
    in_.seekg(here);
    return end > here ? std::uint64_t(end - here) : 0;
  }
  void read(char* data, std::uint64_t bytes) {
    in_.read(data, static_cast<std::streamsize>(bytes));
    if (static_cast<std::uint64_t>(in_.gcount()) != bytes)
      throw std::runtime_error("checkpoint: truncated");
  }
  std::istream& in_;
};

}  // namespace gpf
