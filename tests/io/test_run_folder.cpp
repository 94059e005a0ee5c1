// The output folder's lock and manifest (io/run_folder.hpp), and the trajectory spool's checks
// on resume (io/trajectory_spool.hpp), without the gpf binary.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include "io/atomic_file.hpp"
#include "io/checkpoint_file.hpp"
#include "io/run_folder.hpp"
#include "io/trajectory_spool.hpp"

namespace gpf {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir() {
  const auto dir =
      fs::temp_directory_path() / ("gpf-test-io-" + std::to_string(::getpid()) + "-" +
                                   ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void touch(const fs::path& p, const std::string& text = "x") {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

std::string read(const fs::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::string refusal(const std::function<void()>& f, RunFolderError::Kind kind) {
  try {
    f();
  } catch (const RunFolderError& e) {
    EXPECT_EQ(int(e.kind()), int(kind)) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no RunFolderError";
  return "";
}

RunOutputs everything() {
  RunOutputs o;
  o.checkpoints = o.trajectory = o.frames = o.movie = o.spacetime = true;
  return o;
}

TEST(RunFolder, ASecondLockOnTheFolderIsRefusedNamingTheHolder) {
  const fs::path dir = fresh_dir();
  {
    RunFolder first(dir);
    EXPECT_TRUE(fs::exists(dir / RunFolder::kLockName));
    const std::string m = refusal([&] { RunFolder second(dir); }, RunFolderError::Kind::busy);
    EXPECT_NE(m.find(dir.string() + " is in use by another gpf run"), std::string::npos) << m;
    EXPECT_NE(m.find("pid " + std::to_string(::getpid()) + " on host "), std::string::npos) << m;
  }
  // Released with its holder, and the lock file with it.
  EXPECT_FALSE(fs::exists(dir / RunFolder::kLockName));
  EXPECT_NO_THROW(RunFolder again(dir));
}

TEST(RunFolder, ALinkedLockFileIsRefused) {
  const fs::path dir = fresh_dir();
  touch(dir / "elsewhere");
  fs::create_symlink(dir / "elsewhere", dir / RunFolder::kLockName);
  refusal([&] { RunFolder f(dir); }, RunFolderError::Kind::refused);
  EXPECT_EQ(read(dir / "elsewhere"), "x");
}

TEST(RunFolder, ANewRunListsItsFilesAndAnotherNeedsReplaceToRemoveThem) {
  const fs::path dir = fresh_dir();
  // A temporary of this process (the run's) and one of another process.
  const std::string tmp = ".summary.json.tmp." + std::to_string(::getpid()) + ".0";
  {
    RunFolder f(dir);
    f.begin_new_run(everything(), false, "first");
    for (const std::string name :
         {"run.h5", "summary.json", "checkpoint.gpf", "trajectory.partial", "spacetime.png",
          "movie.mp4", tmp.c_str(), "run.h5.partial", ".summary.json.tmp.1.0"})
      touch(dir / name);
    fs::create_directories(dir / "frames");
    for (int k = 0; k < 3; ++k)
      touch(dir / "frames" / ("frame_00000" + std::to_string(k) + ".png"));
    touch(dir / "movie-parts/part_000000_000003.mp4");
    f.cover_frames(3);
  }
  // Files of the folder that are not the run's.
  touch(dir / "notes.txt");
  touch(dir / "summary.json.bak");
  touch(dir / "frames/notes.txt");

  const std::string m = refusal([&] { RunFolder(dir).check_new_run(everything(), false); },
                                RunFolderError::Kind::refused);
  EXPECT_NE(m.find("holds an unfinished run of first with a checkpoint"), std::string::npos) << m;
  EXPECT_NE(m.find("--force"), std::string::npos) << m;

  RunFolder f(dir);
  f.begin_new_run(everything(), true, "second");
  for (const std::string name :
       {"run.h5", "summary.json", "checkpoint.gpf", "trajectory.partial", "spacetime.png",
        "movie.mp4", tmp.c_str(), "run.h5.partial", "frames/frame_000000.png",
        "frames/frame_000002.png", "movie-parts"})
    EXPECT_FALSE(fs::exists(dir / name)) << name;
  for (const char* name :
       {"notes.txt", "summary.json.bak", "frames/notes.txt", ".summary.json.tmp.1.0"})
    EXPECT_TRUE(fs::exists(dir / name)) << name;
  const auto manifest = nlohmann::json::parse(read(dir / RunFolder::kManifestName));
  EXPECT_EQ(manifest["name"], "second");
  EXPECT_EQ(manifest["state"], "running");
  EXPECT_EQ(manifest["run"], f.run_id());
}

TEST(RunFolder, FilesNoManifestListsAreNeverRemovedNorWrittenOver) {
  const fs::path dir = fresh_dir();
  // An earlier gpf's results, a user's movie and frames, a stray part: nothing lists them.
  for (const char* name : {"run.h5", "movie.mp4", "spacetime.png", "frames/frame_000999.png",
                           "movie-parts/part_000000_000010.mp4"})
    touch(dir / name, "mine");
  RunFolder f(dir);
  for (bool replace : {false, true}) {
    const std::string m = refusal([&] { f.begin_new_run(everything(), replace, "x"); },
                                  RunFolderError::Kind::refused);
    EXPECT_NE(m.find("in the way of the run"), std::string::npos) << m;
    EXPECT_NE(m.find("run.h5"), std::string::npos) << m;
    EXPECT_NE(m.find("neither removes nor writes over"), std::string::npos) << m;
  }
  for (const char* name : {"run.h5", "movie.mp4", "spacetime.png", "frames/frame_000999.png",
                           "movie-parts/part_000000_000010.mp4"})
    EXPECT_EQ(read(dir / name), "mine") << name;
  EXPECT_FALSE(fs::exists(dir / RunFolder::kManifestName));

  // A run that writes none of the user's files leaves them and goes ahead.
  fs::remove(dir / "run.h5");
  EXPECT_NO_THROW(f.begin_new_run(RunOutputs{}, false, "x"));
  for (const char* name : {"movie.mp4", "spacetime.png", "frames/frame_000999.png"})
    EXPECT_EQ(read(dir / name), "mine") << name;
}

TEST(RunFolder, LinksWhereTheRunWritesAreRefused) {
  const fs::path dir = fresh_dir();
  touch(dir / "target", "precious");
  fs::create_symlink(dir / "target", dir / "trajectory.partial");
  fs::create_symlink(dir / "target", dir / "run.h5.partial");
  fs::create_directories(dir / "elsewhere");
  fs::create_directory_symlink(dir / "elsewhere", dir / "frames");
  RunFolder f(dir);
  const std::string m =
      refusal([&] { f.begin_new_run(everything(), true, "x"); }, RunFolderError::Kind::refused);
  for (const char* name : {"trajectory.partial (a symbolic link)",
                           "run.h5.partial (a symbolic link)", "frames (a symbolic link)"})
    EXPECT_NE(m.find(name), std::string::npos) << name << "\n" << m;
  EXPECT_EQ(read(dir / "target"), "precious");
}

TEST(RunFolder, FramesAreListedAheadOfTheirFiles) {
  const fs::path dir = fresh_dir();
  RunFolder f(dir);
  RunOutputs o;
  o.frames = true;
  f.begin_new_run(o, false, "x");
  const auto frames = [&] {
    return nlohmann::json::parse(read(dir / RunFolder::kManifestName))["frames"].get<int>();
  };
  EXPECT_GE(frames(), 1);
  f.cover_frames(RunFolder::kFrameBlock + 5);
  EXPECT_GE(frames(), int(RunFolder::kFrameBlock) + 5);
}

TEST(RunFolder, AResumeNeedsTheManifestOfItsOwnRun) {
  const fs::path dir = fresh_dir();
  {
    RunFolder f(dir);
    refusal([&] { f.begin_resume("0123456789abcdef"); }, RunFolderError::Kind::refused);
  }
  std::string id;
  {
    RunFolder f(dir);
    f.begin_new_run(RunOutputs{}, false, "x");
    id = f.run_id();
  }
  RunFolder f(dir);
  const std::string m =
      refusal([&] { f.begin_resume("0123456789abcdef"); }, RunFolderError::Kind::refused);
  EXPECT_NE(m.find("belongs to run " + id), std::string::npos) << m;
  EXPECT_NO_THROW(f.begin_resume(id));
}

TEST(RunFolder, AFinishedRunIsRefusedUntilReplaced) {
  const fs::path dir = fresh_dir();
  {
    RunFolder f(dir);
    f.begin_new_run(RunOutputs{}, false, "done");
    touch(dir / "run.h5");
    touch(dir / "summary.json");
    f.finish(0);
  }
  RunFolder f(dir);
  const std::string m =
      refusal([&] { f.check_new_run(RunOutputs{}, false); }, RunFolderError::Kind::refused);
  EXPECT_NE(m.find("holds the results of a finished run of done"), std::string::npos) << m;
  EXPECT_NO_THROW(f.begin_new_run(RunOutputs{}, true, "again"));
  EXPECT_FALSE(fs::exists(dir / "run.h5"));
}

// FNV-1a, the checkpoint's checksum, from h over bytes; over n zero bytes it multiplies h by the
// prime n times, which a file of holes needs without reading them.
std::uint64_t fnv(std::uint64_t h, std::string_view bytes) {
  for (const char c : bytes) h = (h ^ static_cast<unsigned char>(c)) * 0x100000001b3ULL;
  return h;
}
std::uint64_t fnv_zeros(std::uint64_t h, std::uint64_t n) {
  std::uint64_t p = 0x100000001b3ULL, r = 1;
  for (; n; n >>= 1, p *= p)
    if (n & 1) r *= p;
  return h * r;
}

// A checkpoint above 4 GiB (its body an array of 4 GiB + 16 bytes, a hole in a sparse file) is
// read whole: sizes and offsets are 64-bit, and nothing but the stream's end limits an array.
TEST(CheckpointFile, AContainerAbove4GiBIsReadWhole) {
  const fs::path dir = fresh_dir();
  const fs::path small = dir / "small.gpf", big = dir / "big.gpf";
  const std::uint64_t n = (std::uint64_t(1) << 32) + 16;
  CheckpointHeader header;
  header.scene_text = "name = \"big\"";
  header.run_id = "0123456789abcdef";
  write_checkpoint(small, header, [&](std::ostream&, ArchiveWriter& w) { w.put(n); });
  std::string head = read(small);
  head.resize(head.size() - 8 - 16);  // the end tag and the trailer
  const std::string tail = "GPFCKEND";
  const std::uint64_t sum = fnv(fnv_zeros(fnv(0xcbf29ce484222325ULL, head), n), tail);
  std::string end = tail + "GPFSUM01" + std::string(8, '\0');
  std::memcpy(end.data() + 16, &sum, 8);
  {
    const int fd = ::open(big.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ASSERT_GE(fd, 0);
    ASSERT_TRUE(write_all_at(fd, head.data(), head.size(), 0));
    ASSERT_TRUE(write_all_at(fd, end.data(), end.size(), head.size() + n));
    ::close(fd);
  }
  ASSERT_EQ(fs::file_size(big), head.size() + n + 24);
  // Read in a child whose address space is 1 GiB: the file is never held in memory whole.
  const pid_t pid = ::fork();
  if (pid == 0) {
    const rlimit limit{rlim_t(1) << 30, rlim_t(1) << 30};
    ::setrlimit(RLIMIT_AS, &limit);
    try {
      CheckpointReader r(big);
      const bool ok = r.header().run_id == header.run_id && r.archive().value<std::uint64_t>() == n;
      r.in().seekg(std::streamoff(n), std::ios::cur);  // over the hole: it was hashed already
      r.finish();
      ::_exit(ok ? 0 : 2);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s\n", e.what());
      ::_exit(1);
    }
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;

  // One byte short: refused as a whole, naming its size.
  fs::resize_file(big, fs::file_size(big) - 1);
  try {
    CheckpointReader cut(big);
    ADD_FAILURE() << "a truncated checkpoint was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(std::to_string(head.size() + n + 23) + " bytes"),
              std::string::npos)
        << e.what();
  }
  fs::remove_all(dir);
}

// An array that claims more than the stream holds is refused before it is allocated.
TEST(CheckpointFile, AnArrayLargerThanTheStreamIsRefusedBeforeItIsAllocated) {
  std::stringstream s;
  ArchiveWriter w(s);
  w.put(std::uint64_t(1) << 60);  // the size of a vector<double>, and nothing after it
  ArchiveReader r(s);
  std::vector<double> v;
  try {
    r.get(v);
    ADD_FAILURE() << "read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("implausible array size"), std::string::npos);
  }
  EXPECT_TRUE(v.empty());
}

TEST(AtomicFile, NeverWritesThroughALink) {
  const fs::path dir = fresh_dir();
  touch(dir / "target", "precious");
  fs::create_symlink(dir / "target", dir / "link");
  EXPECT_THROW(open_no_follow(dir / "link", O_WRONLY | O_TRUNC), std::runtime_error);
  EXPECT_THROW(remove_stale_file(dir / "link"), std::runtime_error);
  // Written atomically over a link: the link is replaced, its target left alone.
  write_file_atomically(dir / "link", "new");
  EXPECT_FALSE(fs::is_symlink(dir / "link"));
  EXPECT_EQ(read(dir / "link"), "new");
  EXPECT_EQ(read(dir / "target"), "precious");
}

Snapshot frame(double t) {
  Snapshot s;
  s.time = t;
  s.x = {1, 2, 3};
  s.y = {1.5, 2.5, 3.5};
  s.vx = {0.1, 0.2, t};
  s.vy = {-0.1, -0.2, -t};
  return s;
}

// Image counts of the three disks, different for each disk and each k.
std::vector<std::int32_t> images(std::int32_t k) {
  return {k, 2 * k, -5 * k};
}

TEST(TrajectorySpool, AResumeKeepsOnlyTheBytesTheCheckpointCounted) {
  const fs::path path = fresh_dir() / "trajectory.partial";
  std::uint64_t bytes = 0, hash = 0;
  {
    TrajectorySpool s(path, 3);
    s.append(1, frame(1), images(1), images(-1));
    s.append(2, frame(2), images(2), images(-2));
    bytes = s.bytes(), hash = s.hash();
    s.append(3, frame(3), images(7), images(7));  // after the "checkpoint": redone
    s.sync();
  }
  TrajectorySpool resumed(path, 3, bytes, hash);
  EXPECT_EQ(fs::file_size(path), bytes);
  resumed.append(3, frame(3), images(3), images(-3));
  int frames = 0;
  resumed.read(3, 10, 5,
               [&](std::int64_t step, const Snapshot& f, std::span<const std::int32_t> image_x,
                   std::span<const std::int32_t> image_y) {
                 EXPECT_EQ(step, ++frames);
                 EXPECT_EQ(f.time, double(step));
                 EXPECT_EQ(f.vx, frame(double(step)).vx);
                 const auto k = std::int32_t(step);
                 EXPECT_EQ(std::vector<std::int32_t>(image_x.begin(), image_x.end()), images(k));
                 EXPECT_EQ(std::vector<std::int32_t>(image_y.begin(), image_y.end()), images(-k));
               });
  EXPECT_EQ(frames, 3);
}

TEST(TrajectorySpool, RefusesAFrameWithoutAnImageCountPerDisk) {
  TrajectorySpool s(fresh_dir() / "trajectory.partial", 3);
  const std::vector<std::int32_t> two{0, 1};
  EXPECT_THROW(s.append(1, frame(1), two, images(1)), std::invalid_argument);
  EXPECT_EQ(s.bytes(), 0u);
}

TEST(TrajectorySpool, AShortOrForeignSpoolIsRefusedAndNeverPadded) {
  const fs::path path = fresh_dir() / "trajectory.partial";
  std::uint64_t bytes = 0, hash = 0;
  {
    TrajectorySpool s(path, 3);
    s.append(1, frame(1), images(0), images(0));
    s.append(2, frame(2), images(0), images(0));
    bytes = s.bytes(), hash = s.hash();
  }
  fs::resize_file(path, bytes - 8);
  try {
    TrajectorySpool resumed(path, 3, bytes, hash);
    ADD_FAILURE() << "a short spool was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("the checkpoint counts " + std::to_string(bytes)),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(fs::file_size(path), bytes - 8);  // not padded
  {
    TrajectorySpool other(path, 3);  // another run's frames, of the same length
    other.append(1, frame(1), images(0), images(0));
    other.append(2, frame(2.5), images(0), images(0));
  }
  try {
    TrajectorySpool resumed(path, 3, bytes, hash);
    ADD_FAILURE() << "a foreign spool was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("are not those the checkpoint counted"), std::string::npos)
        << e.what();
  }
}

TEST(TrajectorySpool, NeverWritesThroughALink) {
  const fs::path dir = fresh_dir();
  touch(dir / "target", "precious");
  fs::create_symlink(dir / "target", dir / "trajectory.partial");
  EXPECT_THROW(TrajectorySpool(dir / "trajectory.partial", 3), std::runtime_error);
  EXPECT_THROW(TrajectorySpool(dir / "trajectory.partial", 3, 0, TrajectorySpool::kHashSeed),
               std::runtime_error);
  EXPECT_EQ(read(dir / "target"), "precious");
}

}  // namespace
}  // namespace gpf
