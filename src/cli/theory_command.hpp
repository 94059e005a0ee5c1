#pragma once
// gpf theory: the steady fully developed flow that Navier-Stokes-order kinetic theory predicts for
// a scene's channel (docs/theory.md), written to DIR/theory.h5 and, with --json, to stdout.
#include <filesystem>
#include <string>
#include <vector>

namespace gpf {

struct TheoryOptions {
  std::filesystem::path scene;
  std::filesystem::path out;           // default: renders/<name>/
  std::vector<std::string> overrides;  // --set section.key=value
  bool json = false;
  int points = 64;                   // Chebyshev intervals across the channel
  std::string contact = "torquato";  // the pair correlation at contact
  std::string command_line;          // stored in theory.h5
  bool stability = false;            // also the linear stability of the steady flow
  std::string k_range;               // "K1:K2:N"; empty: 2 pi j / L, j = 1..16
  std::filesystem::path compare;     // a run of the same scene: bin by bin against it
};

int theory_command(const TheoryOptions& options);

}  // namespace gpf
