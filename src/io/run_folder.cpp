#include "io/run_folder.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "io/atomic_file.hpp"

namespace gpf {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

constexpr char kFormat[] = "gpf run manifest 1";
constexpr char kFramesDir[] = "frames";
constexpr char kPartsDir[] = "movie-parts";
// Written by every run: the results, and the protocol's own files while it runs.
constexpr const char* kAlwaysWritten[] = {"run.h5", "summary.json", "checkpoint.gpf"};

RunFolderError refused(const std::string& message) {
  return RunFolderError(RunFolderError::Kind::refused, message);
}
RunFolderError unusable(const std::string& message) {
  return RunFolderError(RunFolderError::Kind::unusable, message);
}

std::string fmt_error(const std::string& what, int err) {
  return what + ": " + std::strerror(err);
}

enum class Entry { none, file, dir, link, other };

Entry entry_at(const fs::path& p) {
  struct stat st;
  if (::lstat(p.c_str(), &st) != 0) return Entry::none;
  if (S_ISLNK(st.st_mode)) return Entry::link;
  if (S_ISDIR(st.st_mode)) return Entry::dir;
  if (S_ISREG(st.st_mode)) return Entry::file;
  return Entry::other;
}

std::string host_name() {
  char host[256] = {};
  if (::gethostname(host, sizeof host - 1) != 0) return "unknown";
  return host;
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

std::string new_run_id() {
  std::random_device device;
  std::uint64_t id = (std::uint64_t(device()) << 32) ^ device();
  id ^= std::uint64_t(std::chrono::system_clock::now().time_since_epoch().count()) *
        0x9e3779b97f4a7c15ULL;
  id ^= std::uint64_t(::getpid()) << 17;
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(id));
  return text;
}

bool all_digits(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// How gpf writes each file of a run, and so the one form its temporary can take:
// .<file>.tmp.<pid>.<n> (write_file_atomically), <file>.tmp.<pid>.<n> (PNG files),
// <file>.part (movies), <file>.partial (run.h5); the trajectory spool has none.
enum class Temporary { none, hidden, png, part, partial };

Temporary temporary_of(std::string_view file) {
  if (file == "run.h5") return Temporary::partial;
  if (file == "summary.json" || file == "checkpoint.gpf") return Temporary::hidden;
  if (file == "movie.mp4") return Temporary::part;
  if (file.ends_with(".png")) return Temporary::png;  // spacetime.png, the frames
  return Temporary::none;
}

// ".tmp.<pid>.<n>" with pid one of the run's processes: a temporary of another process is not
// the run's, however much its name looks like one.
bool tmp_suffix_of(std::string_view rest, const std::vector<std::int64_t>& pids) {
  if (!rest.starts_with(".tmp.")) return false;
  rest.remove_prefix(5);
  const auto dot = rest.find('.');
  if (dot == std::string_view::npos || !all_digits(rest.substr(0, dot)) ||
      !all_digits(rest.substr(dot + 1)) || dot > 18)
    return false;
  const std::int64_t pid = std::stoll(std::string(rest.substr(0, dot)));
  return std::find(pids.begin(), pids.end(), pid) != pids.end();
}

// Whether name is the temporary that one of the processes pids writes on the way to file.
bool is_temporary_of(std::string_view name, std::string_view file,
                     const std::vector<std::int64_t>& pids) {
  switch (temporary_of(file)) {
    case Temporary::none:
      return false;
    case Temporary::partial:
      return name.size() == file.size() + 8 && name.starts_with(file) && name.ends_with(".partial");
    case Temporary::part:
      return name.size() == file.size() + 5 && name.starts_with(file) && name.ends_with(".part");
    case Temporary::hidden:
      return name.size() > file.size() + 1 && name[0] == '.' &&
             name.substr(1, file.size()) == file &&
             tmp_suffix_of(name.substr(1 + file.size()), pids);
    case Temporary::png:
      return name.size() > file.size() && name.starts_with(file) &&
             tmp_suffix_of(name.substr(file.size()), pids);
  }
  return false;
}

// The file of frame k, frame_%06d.png: six digits, more only when needed.
std::string frame_name(std::uint64_t k) {
  char text[40];
  std::snprintf(text, sizeof text, "frame_%06llu.png", static_cast<unsigned long long>(k));
  return text;
}

// frame_%06d.png exactly (with temporaries of the processes pids, if given): its number.
bool frame_number(std::string_view name, std::uint64_t& k,
                  const std::vector<std::int64_t>* pids = nullptr) {
  if (!name.starts_with("frame_")) return false;
  const auto dot = name.find(".png");
  if (dot == std::string_view::npos) return false;
  const std::string_view digits = name.substr(6, dot - 6);
  if (!all_digits(digits) || digits.size() > 18) return false;
  const std::string_view file = name.substr(0, dot + 4);
  if (name != file && !(pids && is_temporary_of(name, file, *pids))) return false;
  k = std::stoull(std::string(digits));
  return file == frame_name(k);
}

// What the movie writer names its parts: part_%06d_%06d.mp4 (finished), open_%06d.mp4 (being
// written, through open_%06d.mp4.part).
bool is_movie_part(std::string_view name) {
  unsigned long long a = 0, b = 0;
  char text[80];
  const std::string s(name);
  if (std::sscanf(s.c_str(), "part_%llu_%llu.mp4", &a, &b) == 2) {
    std::snprintf(text, sizeof text, "part_%06llu_%06llu.mp4", a, b);
    return s == text;
  }
  if (std::sscanf(s.c_str(), "open_%llu.mp4", &a) == 1) {
    std::snprintf(text, sizeof text, "open_%06llu.mp4", a);
    return s == text || s == std::string(text) + ".part";
  }
  return false;
}

std::vector<std::string> entries(const fs::path& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
    names.push_back(it->path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

std::string listing(const std::vector<std::string>& names, const fs::path& dir) {
  std::string out;
  const std::size_t shown = std::min<std::size_t>(names.size(), 4);
  for (std::size_t i = 0; i < shown; ++i) out += (i ? ", " : "") + (dir / names[i]).string();
  if (names.size() > shown) out += ", and " + std::to_string(names.size() - shown) + " more";
  return out;
}

}  // namespace

RunFolder::RunFolder(fs::path dir) : dir_(std::move(dir)) {
  const fs::path path = dir_ / kLockName;
  // The lock file is removed by the holder that releases it; one opened just before that is no
  // longer the folder's lock, so a lock won on it is tried again on the new file.
  for (int attempt = 0; attempt < 100; ++attempt) {
    const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
    if (fd < 0) {
      const int err = errno;
      if (err == ELOOP)
        throw refused(path.string() + " is a symbolic link; gpf does not lock through links");
      throw unusable(fmt_error("cannot create the lock file " + path.string(), err));
    }
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      if (err != EWOULDBLOCK) {
        ::close(fd);
        throw unusable(fmt_error("cannot lock " + path.string(), err));
      }
      char holder[512] = {};
      const ssize_t n = ::pread(fd, holder, sizeof holder - 1, 0);
      ::close(fd);
      std::string who = n > 0 ? std::string(holder, std::size_t(n)) : "";
      while (!who.empty() && (who.back() == '\n' || who.back() == ' ')) who.pop_back();
      throw RunFolderError(
          RunFolderError::Kind::busy,
          dir_.string() + " is in use by another gpf run (" +
              (who.empty() ? std::string("its pid and host are not written yet") : who) +
              "); two runs never share a folder: wait for it to end, or use another --out");
    }
    struct stat held, named;
    if (::fstat(fd, &held) == 0 && ::lstat(path.c_str(), &named) == 0 &&
        held.st_dev == named.st_dev && held.st_ino == named.st_ino) {
      lock_fd_ = fd;
      break;
    }
    ::close(fd);
  }
  if (lock_fd_ < 0) throw unusable("cannot lock " + path.string() + ": it keeps changing");
  const std::string who = "pid " + std::to_string(::getpid()) + " on host " + host_name() +
                          ", since " + utc_now() + "\n";
  if (::ftruncate(lock_fd_, 0) != 0 ||
      ::pwrite(lock_fd_, who.data(), who.size(), 0) != ssize_t(who.size())) {
    // The lock holds all the same; only the message of a second run would lack the holder.
  }
}

RunFolder::~RunFolder() {
  if (lock_fd_ < 0) return;
  // Unlink while still holding it: whoever opens the name afterwards gets a new file.
  ::unlink((dir_ / kLockName).c_str());
  ::close(lock_fd_);
}

RunFolder::Manifest RunFolder::read_manifest(const fs::path& dir) {
  Manifest m;
  const fs::path path = dir / kManifestName;
  const Entry e = entry_at(path);
  if (e == Entry::none) return m;
  const auto bad = [&](const std::string& why) {
    return refused(path.string() + " " + why +
                   "; gpf cannot tell which files of the folder are a run's: move it away, or "
                   "use another --out");
  };
  if (e != Entry::file) throw bad("is not a regular file");
  std::ifstream in(path);
  Json j;
  try {
    j = Json::parse(in);
    if (!j.is_object() || j.value("format", "") != kFormat) throw bad("is not a gpf run manifest");
    m.present = true;
    m.run = j.at("run").get<std::string>();
    m.name = j.value("name", "");
    m.state = j.value("state", "");
    for (const auto& f : j.at("files")) {
      const std::string name = f.get<std::string>();
      // Names in the folder itself, nothing above or below it.
      if (name.empty() || name.find('/') != std::string::npos || name == "." || name == "..")
        throw bad("lists a file outside the folder (" + name + ")");
      m.files.push_back(name);
    }
    if (j.contains("frames")) {
      m.frames = true;
      m.frames_end = j["frames"].get<std::uint64_t>();
    }
    m.movie_parts = j.value("movie_parts", false);
    for (const auto& pid : j.value("pids", Json::array()))
      m.pids.push_back(pid.get<std::int64_t>());
    for (const auto& d : j.value("created_dirs", Json::array())) {
      const std::string name = d.get<std::string>();
      if (name != kFramesDir && name != kPartsDir)
        throw bad("lists an unknown folder (" + name + ")");
      m.created_dirs.push_back(name);
    }
  } catch (const Json::exception& e) {
    throw bad(std::string("cannot be read (") + e.what() + ")");
  }
  return m;
}

void RunFolder::write_manifest() const {
  const Manifest& m = manifest_;
  Json j;
  j["format"] = kFormat;
  j["run"] = m.run;
  j["name"] = m.name;
  j["state"] = m.state;
  j["pid"] = ::getpid();
  j["pids"] = m.pids;
  j["host"] = host_name();
  j["updated"] = utc_now();
  j["files"] = m.files;
  if (m.frames) j["frames"] = m.frames_end;
  j["movie_parts"] = m.movie_parts;
  j["created_dirs"] = m.created_dirs;
  j["note"] =
      "The files this run writes (frames/frame_%06d.png below the number 'frames', "
      "movie-parts/part_%06d_%06d.mp4 and open_%06d.mp4), and their temporaries (those of "
      "the processes 'pids'): gpf removes only these, when --force replaces the run.";
  try {
    write_file_atomically(dir_ / kManifestName, j.dump(2) + "\n");
  } catch (const std::runtime_error& e) {
    throw unusable(e.what());
  }
}

std::vector<std::string> RunFolder::existing_files(const fs::path& dir, const Manifest& m) {
  std::vector<std::string> out;
  if (!m.present) return out;
  for (const std::string& name : entries(dir)) {
    if (name == kLockName || name == kManifestName) continue;
    for (const std::string& f : m.files)
      if (name == f || is_temporary_of(name, f, m.pids)) {
        out.push_back(name);
        break;
      }
  }
  if (m.frames && entry_at(dir / kFramesDir) == Entry::dir)
    for (const std::string& name : entries(dir / kFramesDir)) {
      std::uint64_t k = 0;
      if (frame_number(name, k, &m.pids) && k < m.frames_end)
        out.push_back(std::string(kFramesDir) + "/" + name);
    }
  if (m.movie_parts && entry_at(dir / kPartsDir) == Entry::dir)
    for (const std::string& name : entries(dir / kPartsDir))
      if (is_movie_part(name)) out.push_back(std::string(kPartsDir) + "/" + name);
  return out;
}

std::vector<std::string> RunFolder::in_the_way(const RunOutputs& o, const Manifest& old) const {
  std::vector<std::string> names;
  const auto listed = [&](const std::string& name) {
    return old.present && std::find(old.files.begin(), old.files.end(), name) != old.files.end();
  };
  const std::vector<std::int64_t> self{::getpid()};
  std::vector<std::string> written;
  if (o.results) {
    written.assign(std::begin(kAlwaysWritten), std::end(kAlwaysWritten));
    written.push_back("trajectory.partial");
  }
  if (o.spacetime) written.push_back("spacetime.png");
  if (o.movie) written.push_back("movie.mp4");
  const std::vector<std::string> here = entries(dir_);
  const auto shown = [&](const std::string& name) {
    const Entry e = entry_at(dir_ / name);
    return e == Entry::link  ? name + " (a symbolic link)"
           : e == Entry::dir ? name + " (a folder)"
                             : name;
  };
  for (const std::string& f : written)
    for (const std::string& name : here)
      if ((name == f || is_temporary_of(name, f, self)) && !listed(f)) names.push_back(shown(name));
  for (const char* name : {kLockName, kManifestName})
    if (entry_at(dir_ / name) == Entry::link) names.push_back(shown(name));
  const auto subfolder = [&](const char* sub, auto is_ours, auto owned) {
    const Entry e = entry_at(dir_ / sub);
    if (e == Entry::none || e == Entry::dir) {
      if (e == Entry::dir)
        for (const std::string& name : entries(dir_ / sub))
          if (is_ours(name) && !owned(name)) names.push_back(std::string(sub) + "/" + name);
      return;
    }
    // A link, or a file, where the run needs a folder of its own.
    names.push_back(std::string(sub) +
                    (e == Entry::link ? " (a symbolic link)" : " (not a folder)"));
  };
  if (o.frames)
    subfolder(
        kFramesDir,
        [&](const std::string& n) {
          std::uint64_t k;
          return frame_number(n, k, &self);
        },
        [&](const std::string& n) {
          std::uint64_t k = 0;
          return frame_number(n, k, &old.pids) && old.frames && k < old.frames_end &&
                 entry_at(dir_ / kFramesDir / n) == Entry::file;
        });
  if (o.movie)
    subfolder(
        kPartsDir, [](const std::string& n) { return is_movie_part(n); },
        [&](const std::string&) { return old.movie_parts; });
  return names;
}

void RunFolder::check_new_run(const RunOutputs& outputs, bool replace) const {
  const Manifest old = read_manifest(dir_);
  const std::vector<std::string> old_files = existing_files(dir_, old);
  if (!old_files.empty() && !replace) {
    const bool checkpoint =
        std::find(old_files.begin(), old_files.end(), "checkpoint.gpf") != old_files.end();
    const std::string of = old.name.empty() ? "" : " of " + old.name;
    const std::string what =
        old.state == "finished" ? "the results of a finished run" + of
        : checkpoint
            ? "an unfinished run" + of + " with a checkpoint (gpf run --resume " + dir_.string() +
                  " continues it)"
            : "the files of an unfinished run" + of + ", which cannot be resumed (no checkpoint)";
    throw refused(dir_.string() + " holds " + what + ": " + listing(old_files, dir_) +
                  "; use --force to replace it (gpf removes the files its manifest " +
                  kManifestName + " lists, and only those), or another --out");
  }
  const std::vector<std::string> blocking = in_the_way(outputs, old);
  if (!blocking.empty()) {
    const bool one = blocking.size() == 1;
    throw refused(listing(blocking, dir_) + (one ? " is" : " are") +
                  " in the way of the run: it writes there, and no gpf manifest lists " +
                  (one ? "it" : "them") + " (not written by gpf, or by an earlier gpf without " +
                  kManifestName + "); gpf neither removes nor writes over " +
                  (one ? "such a file: move it" : "such files: move them") +
                  " away, or use another --out");
  }
}

void RunFolder::begin_new_run(const RunOutputs& outputs, bool replace, const std::string& name) {
  check_new_run(outputs, replace);
  const Manifest old = read_manifest(dir_);
  for (const std::string& f : existing_files(dir_, old))
    if (::unlink((dir_ / f).c_str()) != 0 && errno != ENOENT)
      throw unusable(
          fmt_error("cannot remove " + (dir_ / f).string() + " of the run replaced", errno));
  for (const std::string& d : old.created_dirs) ::rmdir((dir_ / d).c_str());  // if empty
  Manifest& m = manifest_;
  m = Manifest{};
  m.present = true;
  m.run = run_id_ = new_run_id();
  m.name = name;
  m.state = "running";
  m.pids = {::getpid()};
  if (outputs.results) m.files = {"run.h5", "summary.json", "checkpoint.gpf"};
  if (outputs.trajectory) m.files.push_back("trajectory.partial");
  if (outputs.spacetime) m.files.push_back("spacetime.png");
  if (outputs.movie) m.files.push_back("movie.mp4");
  m.frames = outputs.frames;
  m.frames_end = outputs.frames ? kFrameBlock : 0;
  m.movie_parts = outputs.movie;
  if (outputs.frames && entry_at(dir_ / kFramesDir) == Entry::none)
    m.created_dirs.push_back(kFramesDir);
  if (outputs.movie && entry_at(dir_ / kPartsDir) == Entry::none)
    m.created_dirs.push_back(kPartsDir);
  write_manifest();
}

void RunFolder::begin_resume(const std::string& run_id) {
  Manifest m = read_manifest(dir_);
  if (!m.present)
    throw refused((dir_ / kManifestName).string() +
                  " is missing, so gpf cannot tell which files of the folder are this run's; "
                  "the run cannot be resumed");
  if (m.run != run_id)
    throw refused((dir_ / kManifestName).string() + " belongs to run " + m.run +
                  ", the checkpoint to run " + run_id +
                  ": the folder's files are not the checkpoint's; the run cannot be resumed");
  // A link planted where the run writes (between a kill and this resume) is refused: a rename
  // over it would replace it, a write through it would change its target.
  std::vector<std::string> written = m.files;
  for (const std::string& f : m.files)
    if (temporary_of(f) == Temporary::partial)
      written.push_back(f + ".partial");
    else if (temporary_of(f) == Temporary::part)
      written.push_back(f + ".part");
  if (m.frames) written.push_back(kFramesDir);
  if (m.movie_parts) written.push_back(kPartsDir);
  for (const std::string& f : written)
    if (entry_at(dir_ / f) == Entry::link)
      throw refused((dir_ / f).string() +
                    ": it is a symbolic link, which gpf does not write through; the run cannot "
                    "be resumed: remove the link");
  // The temporaries of the processes that ran before: they died with them (this process holds
  // the lock), and a file half written is written again.
  for (const std::string& f : existing_files(dir_, m)) {
    const std::string name = fs::path(f).filename().string();
    std::uint64_t k = 0;
    const bool frame = frame_number(name, k, &m.pids);
    const bool temporary =
        frame ? name != frame_name(k)
              : std::any_of(m.files.begin(), m.files.end(), [&](const std::string& file) {
                  return name != file && is_temporary_of(name, file, m.pids) &&
                         temporary_of(file) != Temporary::partial &&
                         temporary_of(file) != Temporary::part;
                });
    if (temporary && ::unlink((dir_ / f).c_str()) != 0 && errno != ENOENT)
      throw unusable(fmt_error("cannot remove the stale " + (dir_ / f).string(), errno));
  }
  manifest_ = std::move(m);
  run_id_ = run_id;
  manifest_.state = "running";
  manifest_.pids.push_back(::getpid());
  write_manifest();
}

void RunFolder::cover_frames(std::uint64_t end) {
  if (!manifest_.frames || end <= manifest_.frames_end) return;
  manifest_.frames_end = (end / kFrameBlock + 1) * kFrameBlock;
  write_manifest();
}

void RunFolder::finish(std::uint64_t frames_drawn) {
  Manifest& m = manifest_;
  m.state = "finished";
  // Exactly the frames drawn: a frame_%06d.png beyond them is not the run's.
  if (m.frames) m.frames_end = frames_drawn;
  std::erase_if(m.files, [&](const std::string& f) {
    return entry_at(dir_ / f) == Entry::none &&
           (f == "checkpoint.gpf" || f == "trajectory.partial");
  });
  if (m.movie_parts && entry_at(dir_ / kPartsDir) == Entry::none) {
    m.movie_parts = false;
    std::erase(m.created_dirs, std::string(kPartsDir));
  }
  write_manifest();
}

}  // namespace gpf
