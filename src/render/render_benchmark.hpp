#pragma once
// The renderer's benchmark (`gpf bench --render`, build/render_bench): prints frames per second
// at 1920x1080 for N = 900 (the paper's channel) and N = 1e5, with the disk pass, whole frames,
// PNG writing and H.264 encoding measured separately. Prints figures, asserts nothing.
#include <cstdio>

namespace gpf::render {

struct RenderBenchOptions {
  int frames = 10;  // timed frames per figure (the median is printed), after one warm-up
  int width = 1920, height = 1080;
};

// Returns 0, or 1 if no GL context could be made at all.
int run_render_benchmark(const RenderBenchOptions& options, std::FILE* out = stdout);

}  // namespace gpf::render
