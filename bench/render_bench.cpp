// build/render_bench [frames]: the renderer benchmark, as `gpf bench --render` prints it
// (src/render/render_benchmark.cpp). Prints figures, asserts nothing.
#include <algorithm>
#include <cstdlib>

#include "render/render_benchmark.hpp"

int main(int argc, char** argv) {
  gpf::render::RenderBenchOptions o;
  if (argc > 1) o.frames = std::max(3, std::atoi(argv[1]));
  return gpf::render::run_render_benchmark(o);
}
