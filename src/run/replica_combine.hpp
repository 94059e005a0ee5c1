#pragma once
// The replicas of one point - the same scene run with the seeds s, s + 1, ... - combined into one
// result beside their folders: combined.h5, the replica mean and standard error of every result
// of their run.h5, and combined.json, the same for the headline numbers of their summary.json
// (docs/file-format.md, "Replicas").
#include <cstddef>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace gpf {

// Replicas that cannot be combined: one not finished, scenes that differ in more than the seed,
// another gpf, a seed twice, datasets that differ. The message names the folders and the key.
class ReplicaError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One dataset over R replicas, element by element: values[r] and errors[r] (the replicas'
// single-run errors; empty when the dataset has none) all of one size.
struct CombinedValues {
  std::vector<double> mean;        // sum x_r / R
  std::vector<double> err;         // sample standard deviation (R - 1) / sqrt(R)
  std::vector<double> err_single;  // mean of errors[r]; empty without errors
  // Reduced chi-square of the replicas about their mean with their own errors:
  // sum (x_r - mean)^2 / err_r^2 / ((R - 1) n) over the n elements where every x_r and err_r is
  // finite and every err_r > 0. About 1 when the single-run errors are right; NaN when n = 0.
  double chi2 = 0;
  std::size_t chi2_elements = 0;  // n
};

// An element that is not finite in one replica is NaN in mean, err and err_single (not defined
// there). std::invalid_argument for fewer than 2 replicas or sizes that differ.
CombinedValues combine_values(const std::vector<std::vector<double>>& values,
                              const std::vector<std::vector<double>>& errors);

inline constexpr char kCombinedH5[] = "combined.h5";
inline constexpr char kCombinedJson[] = "combined.json";

struct ReplicaSet {
  std::filesystem::path dir;                    // the point's folder: combined.* go here
  std::vector<std::filesystem::path> replicas;  // finished run folders, in seed order
};

// True if dir/combined.h5 or dir/combined.json is missing or older than a replica's run.h5.
bool combined_outdated(const ReplicaSet& set);

// Writes dir/combined.h5 and dir/combined.json, each under a temporary name and renamed when
// whole, while holding a lock on dir (two Slurm tasks that end together combine one at a time).
// command_line is recorded in /parameters/command_line. Throws ReplicaError.
void combine_replicas(const ReplicaSet& set, const std::string& command_line);

}  // namespace gpf
