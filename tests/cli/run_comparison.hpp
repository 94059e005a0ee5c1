#pragma once
// Two run.h5 files that must hold the same results to the bit: a run against its resumed,
// stopped or requeued twin.
#include <gtest/gtest.h>

#include <cstddef>
#include <filesystem>
#include <optional>

#include "cli_test_support.hpp"
#include "engine/snapshot.hpp"
#include "h5md/h5md_reader.hpp"

namespace gpf_test {

// Every observable and time series, and with min_frames every trajectory frame (there must be
// more than min_frames of them).
inline void expect_identical_runs(const std::filesystem::path& a, const std::filesystem::path& b,
                                  std::optional<std::size_t> min_frames) {
  const gpf::H5mdReader ra(a), rb(b);
  ASSERT_EQ(ra.observables(), rb.observables());
  ASSERT_FALSE(ra.observables().empty());
  for (const auto& path : ra.observables())
    EXPECT_TRUE(same_bits(ra.read(path).values, rb.read(path).values)) << a << ": " << path;
  ASSERT_EQ(ra.series(), rb.series());
  for (const auto& name : ra.series()) {
    const auto sa = ra.read_series(name), sb = rb.read_series(name);
    EXPECT_TRUE(same_bits(sa.value, sb.value) && same_bits(sa.time, sb.time)) << a << ": " << name;
  }
  if (!min_frames) return;
  ASSERT_EQ(ra.frames(), rb.frames());
  ASSERT_GT(ra.frames(), *min_frames);
  gpf::Snapshot fa, fb;
  for (std::size_t k = 0; k < ra.frames(); ++k) {
    EXPECT_EQ(ra.read_frame(k, fa), rb.read_frame(k, fb));
    EXPECT_TRUE(same_bits(fa.x, fb.x) && same_bits(fa.vx, fb.vx) && same_bits(fa.vy, fb.vy))
        << a << ": frame " << k;
  }
}

}  // namespace gpf_test
