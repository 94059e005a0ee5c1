#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "engine/event_queue.hpp"

TEST(EventQueue, TopIsAlwaysTheEarliestUnderRandomUpdates) {
  const int n = 1000;
  gpf::EventQueue q(n);
  std::vector<double> ref(n, __builtin_inf());
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> t(0, 100);
  std::uniform_int_distribution<int> id(0, n - 1);
  for (int k = 0; k < 200000; ++k) {
    const int i = (k % 3 == 0) ? q.top() : id(rng);  // mix top updates (the common case)
    const double v = t(rng);
    q.update(i, v);
    ref[i] = v;
    const auto it = std::min_element(ref.begin(), ref.end());
    ASSERT_EQ(q.top_time(), *it);
    ASSERT_EQ(ref[q.top()], *it);
    ASSERT_EQ(q.time_of(i), v);
  }
}
