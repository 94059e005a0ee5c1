#pragma once
// Whole-file writes that never leave a half-written file behind: readers see either the old
// contents or the new ones, also after a crash or a full disk.
#include <cstdint>
#include <filesystem>
#include <string_view>

namespace gpf {

// Writes contents to a temporary file in the same directory, flushes it to disk and renames it
// over path. Throws std::runtime_error naming path if any step fails (the temporary is removed).
void write_file_atomically(const std::filesystem::path& path, std::string_view contents);

// pwrite(2) until all n bytes of data are written at offset; false with errno set on failure
// (EIO for a write that makes no progress).
bool write_all_at(int fd, const char* data, std::size_t n, std::uint64_t offset);

// open(2) that never follows a symbolic link in the last component (O_NOFOLLOW, O_CLOEXEC
// added): a link planted where gpf writes would otherwise make it write into the link's target.
// Returns the descriptor; throws std::runtime_error "cannot write <path>: <why>" (a link: "is a
// symbolic link, which gpf does not write through").
int open_no_follow(const std::filesystem::path& path, int flags, unsigned mode = 0666);

// Makes room for a file gpf is about to create under a name of its own (a temporary, a
// .partial): removes a regular file left there by an earlier, aborted write; throws
// std::runtime_error if a symbolic link or anything but a regular file is there.
void remove_stale_file(const std::filesystem::path& path);

// The same for a file written piece by piece (an export of many frames): the pieces go to a
// hidden temporary beside path, and commit() syncs it and renames it over path. Destroyed
// without commit() (an error, an exception), it removes the temporary: path is never touched.
// Errors throw std::runtime_error "cannot write <path>: <what>: <reason>".
class AtomicFileWriter {
 public:
  explicit AtomicFileWriter(const std::filesystem::path& path);
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;
  ~AtomicFileWriter();

  // Appends bytes at the end.
  void write(std::string_view bytes);
  // Overwrites bytes at offset (inside what was written, e.g. a header written first as a
  // placeholder); the end stays where it was unless the bytes reach beyond it.
  void write_at(std::uint64_t offset, std::string_view bytes);
  // Bytes written so far (the offset the next write() starts at).
  std::uint64_t size() const { return size_; }

  // Syncs, closes and renames the temporary to path. Any use afterwards throws
  // std::logic_error.
  void commit();

  const std::filesystem::path& path() const { return path_; }

 private:
  [[noreturn]] void fail(const char* what, int err);
  std::filesystem::path path_, tmp_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
};

}  // namespace gpf
