// The engine's large arrays: huge-page aligned above the threshold, ordinary below, and the
// right deallocation for each (a mismatch would corrupt the heap on the growth below).
#include <gtest/gtest.h>

#include <cstdint>

#include "engine/big_vector.hpp"

using gpf::BigVector;
using gpf::HugePageAllocator;

TEST(BigVector, LargeArraysStartOnAHugePageAndKeepTheirValuesWhenTheyGrow) {
  constexpr std::size_t kHuge = HugePageAllocator<int>::kHugePage;
  BigVector<std::uint64_t> v;
  for (std::uint64_t k = 0; k < 3 * HugePageAllocator<int>::kMinBytes / 8; ++k) {
    v.push_back(k * k);  // crosses the threshold: small blocks first, then huge-page ones
    if (v.capacity() * 8 >= HugePageAllocator<int>::kMinBytes) {
      ASSERT_EQ(reinterpret_cast<std::uintptr_t>(v.data()) % kHuge, 0u) << "size " << v.size();
    }
  }
  for (std::uint64_t k = 0; k < v.size(); ++k) ASSERT_EQ(v[k], k * k);
  v.resize(10);
  v.shrink_to_fit();  // back below the threshold
  EXPECT_EQ(v[9], 81u);
}

TEST(BigVector, KeepsTheAlignmentOfItsType) {
  struct alignas(64) Line {
    double v[8];
  };
  BigVector<Line> small(3), large(HugePageAllocator<Line>::kMinBytes / sizeof(Line) + 1);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(small.data()) % 64, 0u);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(large.data()) % 64, 0u);
}
