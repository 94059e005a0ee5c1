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

}  // namespace

void write_file_atomically(const std::filesystem::path& path, std::string_view contents) {
  if (path.filename().empty()) fail(path, "not a file name", EINVAL);
  const std::filesystem::path tmp = temporary_name(path);
  // O_EXCL: never a file that is already there, nor a link planted under the temporary name.
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC | O_NOFOLLOW, 0666);
  if (fd < 0) fail(path, "cannot create " + tmp.string(), errno);

  auto abandon = [&](const std::string& what) {
    const int err = errno;
    ::close(fd);
    ::unlink(tmp.c_str());
    fail(path, what, err);
  };
  const char* p = contents.data();
  size_t left = contents.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      abandon("write failed");
    }
    p += n;
    left -= static_cast<size_t>(n);
  }
  // Data on disk before the rename makes it visible, or a crash could publish an empty file.
  if (::fsync(fd) != 0) abandon("fsync failed");
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    fail(path, "close failed", err);
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    fail(path, "rename failed", err);
  }
  // Make the rename itself durable; a failure here does not undo a completed write, so ignore it.
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : ".";
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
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
    throw std::runtime_error("cannot write " + path.string() + ": something else than a file is there");
  if (::unlink(path.c_str()) != 0 && errno != ENOENT) fail(path, "cannot remove the stale file", errno);
}

}  // namespace gpf
