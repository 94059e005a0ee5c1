#pragma once
// gpf bench: engine speed on standard cases (implemented in bench_command.cpp).
#include <string>

namespace gpf {

struct BenchOptions {
  std::string only;
  double seconds = 2.0;
  int repeat = 1;  // measurements per case; the fastest is printed, with the slowest's ratio
  bool quiet = false;
};

int run_bench(const BenchOptions&);

}  // namespace gpf
