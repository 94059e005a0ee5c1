#include "io/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>

namespace gpf {
namespace {

[[noreturn]] void fail(const std::filesystem::path& path, const std::string& what, int err) {
  throw std::runtime_error("cannot write " + path.string() + ": " + what + ": " +
                           std::strerror(err));
}

// Unique within the process (counter) and across processes (pid): two writers of the same file
// never share a temporary.
std::filesystem::path temporary_name(const std::filesystem::path& path) {
  static std::atomic<unsigned> counter{0};
  // Appended piece by piece: `"." + std::string` trips a false -Wrestrict in GCC 12.
  std::string name(1, '.');
  name += path.filename().string();
  name += ".tmp.";
  name += std::to_string(::getpid());
  name += '.';
  name += std::to_string(counter++);
  std::filesystem::path tmp = path;
  tmp.replace_filename(name);
  return tmp;
}

// Make a rename durable; a failure here does not undo a completed write, so it is ignored.
void sync_directory_of(const std::filesystem::path& path) {
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : ".";
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

}  // namespace

AtomicFileWriter::AtomicFileWriter(const std::filesystem::path& path)
    : path_(path), tmp_(temporary_name(path)) {
  if (path.filename().empty()) gpf::fail(path, "not a file name", EINVAL);
  fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC | O_NOFOLLOW, 0666);
  // O_EXCL and O_NOFOLLOW: never a file that is already there, nor a link planted under the
  // temporary name.
  if (fd_ < 0) gpf::fail(path, "cannot create " + tmp_.string(), errno);
}

AtomicFileWriter::~AtomicFileWriter() {
  if (fd_ < 0) return;
  ::close(fd_);
  ::unlink(tmp_.c_str());
}

void AtomicFileWriter::fail(const char* what, int err) {
  ::close(fd_);
  fd_ = -1;
  ::unlink(tmp_.c_str());
  gpf::fail(path_, what, err);
}

void AtomicFileWriter::write(std::string_view bytes) {
  write_at(size_, bytes);
}

void AtomicFileWriter::write_at(std::uint64_t offset, std::string_view bytes) {
  if (fd_ < 0) throw std::logic_error("AtomicFileWriter: " + path_.string() + " is closed");
  if (!write_all_at(fd_, bytes.data(), bytes.size(), offset)) fail("write failed", errno);
  size_ = std::max<std::uint64_t>(size_, offset + bytes.size());
}

void AtomicFileWriter::commit() {
  if (fd_ < 0) throw std::logic_error("AtomicFileWriter: " + path_.string() + " is closed");
  // Data on disk before the rename makes it visible, or a crash could publish an empty file.
  if (::fsync(fd_) != 0) fail("fsync failed", errno);
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp_.c_str());
    gpf::fail(path_, "close failed", err);
  }
  if (::rename(tmp_.c_str(), path_.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp_.c_str());
    gpf::fail(path_, "rename failed", err);
  }
  sync_directory_of(path_);
}

void write_file_atomically(const std::filesystem::path& path, std::string_view contents) {
  AtomicFileWriter file(path);
  file.write(contents);
  file.commit();
}

int open_no_follow(const std::filesystem::path& path, int flags, unsigned mode) {
  const int fd = ::open(path.c_str(), flags | O_NOFOLLOW | O_CLOEXEC, mode);
  if (fd >= 0) return fd;
  const int err = errno;
  if (err == ELOOP)
    throw std::runtime_error("cannot write " + path.string() +
                             ": it is a symbolic link, which gpf does not write through");
  fail(path, "cannot open", err);
}

void remove_stale_file(const std::filesystem::path& path) {
  struct stat st;
  if (::lstat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) return;
    fail(path, "cannot look at it", errno);
  }
  if (S_ISLNK(st.st_mode))
    throw std::runtime_error("cannot write " + path.string() +
                             ": it is a symbolic link, which gpf does not write through");
  if (!S_ISREG(st.st_mode))
    throw std::runtime_error("cannot write " + path.string() +
                             ": something else than a file is there");
  if (::unlink(path.c_str()) != 0 && errno != ENOENT)
    fail(path, "cannot remove the stale file", errno);
}

bool write_all_at(int fd, const char* data, std::size_t n, std::uint64_t offset) {
  while (n > 0) {
    const ssize_t w = ::pwrite(fd, data, n, off_t(offset));
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    if (w == 0) {
      errno = EIO;
      return false;
    }
    data += w, n -= std::size_t(w), offset += std::uint64_t(w);
  }
  return true;
}

}  // namespace gpf
