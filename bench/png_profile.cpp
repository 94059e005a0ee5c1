// PNG writing of real frames: reads each PNG given (frames of gpf run or gpf render), writes
// it again REPEAT times with write_png's defaults (or N threads) and prints the median wall and CPU
// time (of all threads) per frame, the written size, and whether it reads back identical. Usage:
// png_profile [--threads N] REPEAT FRAME.png...
//   build/gpf run scenes/quickstart.toml --set render.every=5 --out /tmp/qs-frames
//   build/png_profile 5 /tmp/qs-frames/frames/frame_0000{10..19}.png
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <string>
#include <vector>

#include "render/output/png_writer.hpp"

namespace {

double cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  gpf::render::PngOptions options;
  if (argc > 2 && std::string(argv[1]) == "--threads") {
    options.threads = std::atoi(argv[2]);
    argc -= 2;
    argv += 2;
  }
  if (argc < 3) {
    std::fprintf(stderr, "usage: png_profile [--threads N] REPEAT FRAME.png...\n");
    return 2;
  }
  const int repeat = std::max(1, std::atoi(argv[1]));
  const auto out = std::filesystem::temp_directory_path() / "gpf_png_profile.png";
  std::vector<double> wall, cpu;
  double bytes = 0, input_bytes = 0;
  bool identical = true;
  for (int a = 2; a < argc; ++a) {
    const gpf::render::Image image = gpf::render::read_png(argv[a]);
    input_bytes += double(std::filesystem::file_size(argv[a]));
    for (int r = 0; r < repeat; ++r) {
      const double c0 = cpu_ms();
      const auto w0 = std::chrono::steady_clock::now();
      gpf::render::write_png(out, image, options);
      wall.push_back(
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count());
      cpu.push_back(cpu_ms() - c0);
    }
    bytes += double(std::filesystem::file_size(out));
    identical = identical && gpf::render::read_png(out).rgba == image.rgba;
  }
  const int frames = argc - 2;
  std::printf(
      "%d frames x %d: median %.1f ms wall, %.1f ms CPU a frame; %.0f kB a frame (input "
      "%.0f kB); %s\n",
      frames, repeat, median(wall), median(cpu), bytes / frames / 1024, input_bytes / frames / 1024,
      identical ? "read back identical" : "READ BACK DIFFERS");
  std::filesystem::remove(out);
  return identical ? 0 : 1;
}
