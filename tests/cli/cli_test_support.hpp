#pragma once
// Small helpers shared by the end-to-end tests of the gpf binary.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

extern "C" {
#include <libavformat/avformat.h>
}

namespace gpf_test {

struct Outcome {
  int status = -1;
  std::string out, err;
};

// A fresh, empty folder for the running test: named by prefix, the process id and the test, so
// that concurrent test runs (ctest -j, other build trees) never share one.
inline std::filesystem::path fresh_test_dir(const std::string& prefix) {
  const auto dir = std::filesystem::temp_directory_path() /
                   (prefix + "-" + std::to_string(::getpid()) + "-" +
                    ::testing::UnitTest::GetInstance()->current_test_info()->name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline nlohmann::json read_json(const std::filesystem::path& p) {
  return nlohmann::json::parse(read_text(p));
}

inline bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

// What a player sees in an MP4 file: its video stream's size, frame rate and number of frames
// (one packet per frame in MP4). All zero if the file cannot be opened.
struct MovieInfo {
  int width = 0, height = 0;
  double fps = 0;
  long frames = 0;
};

inline MovieInfo probe_movie(const std::filesystem::path& p) {
  MovieInfo info;
  AVFormatContext* format = nullptr;
  if (avformat_open_input(&format, p.c_str(), nullptr, nullptr) < 0) return info;
  avformat_find_stream_info(format, nullptr);
  const int index = av_find_best_stream(format, AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
  if (index >= 0) {
    const AVStream* stream = format->streams[index];
    info.width = stream->codecpar->width;
    info.height = stream->codecpar->height;
    info.fps = av_q2d(stream->avg_frame_rate);
    AVPacket* packet = av_packet_alloc();
    while (av_read_frame(format, packet) >= 0) {
      info.frames += packet->stream_index == index;
      av_packet_unref(packet);
    }
    av_packet_free(&packet);
  }
  avformat_close_input(&format);
  return info;
}

// Runs the gpf binary (GPF_BINARY) with args from the directory cwd, CI unset so that it sees
// a normal environment; stdout and stderr go through files in scratch (so there is no progress
// line either way).
inline Outcome run_gpf(const std::filesystem::path& cwd, const std::filesystem::path& scratch,
                       const std::string& args) {
  const auto out = scratch / "stdout.txt", err = scratch / "stderr.txt";
  const std::string cmd = "cd '" + cwd.string() + "' && env -u CI '" GPF_BINARY "' " + args +
                          " >'" + out.string() + "' 2>'" + err.string() + "'";
  const int rc = std::system(cmd.c_str());
  Outcome o;
  o.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  o.out = read_text(out);
  o.err = read_text(err);
  return o;
}

// A test with a scratch folder of its own (fresh_test_dir(prefix), removed afterwards) in which
// gpf runs and scenes are written.
class ScratchTest : public ::testing::Test {
 protected:
  explicit ScratchTest(std::string prefix) : prefix_(std::move(prefix)) {}
  void SetUp() override { dir_ = fresh_test_dir(prefix_); }
  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  std::filesystem::path write_scene(const std::string& name, const std::string& text) {
    const std::filesystem::path p = dir_ / name;
    std::ofstream(p) << text;
    return p;
  }
  Outcome gpf(const std::string& args) { return run_gpf(dir_, dir_, args); }

  std::filesystem::path dir_;

 private:
  std::string prefix_;
};

}  // namespace gpf_test
