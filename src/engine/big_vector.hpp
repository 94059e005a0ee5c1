#pragma once
// std::vector for the engine's large arrays (disk records, predictions, cells, queue), whose
// memory is asked for in transparent huge pages (2 MB). A million-disk run touches a few hundred
// MB at random: with 4 kB pages nearly every access also misses the TLB, and in a virtual
// machine a page walk is itself a chain of misses. Where the system gives huge pages only on
// request (transparent_hugepage = madvise, the default of many distributions) this is the
// request; elsewhere it changes nothing. Small arrays take the ordinary allocator.
#include <cstddef>
#include <cstdlib>
#include <new>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace gpf {

template <class T>
struct HugePageAllocator {
  using value_type = T;
  static constexpr std::size_t kHugePage = std::size_t(2) << 20;
  // Below this a huge page would mostly hold nothing.
  static constexpr std::size_t kMinBytes = 2 * kHugePage;

  HugePageAllocator() = default;
  template <class U>
  HugePageAllocator(const HugePageAllocator<U>&) {}

  T* allocate(std::size_t n) {
    if (n > (std::size_t(1) << 62) / sizeof(T)) throw std::bad_array_new_length();
    const std::size_t bytes = n * sizeof(T);
    if (bytes < kMinBytes)
      return static_cast<T*>(::operator new(bytes, std::align_val_t(alignof(T))));
    const std::size_t rounded = (bytes + kHugePage - 1) / kHugePage * kHugePage;
    void* p = std::aligned_alloc(kHugePage, rounded);
    if (!p) throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    madvise(p, rounded, MADV_HUGEPAGE);  // before the first touch; a refusal changes nothing
#endif
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t n) {
    if (n * sizeof(T) < kMinBytes)
      ::operator delete(p, std::align_val_t(alignof(T)));
    else
      std::free(p);
  }
  friend bool operator==(const HugePageAllocator&, const HugePageAllocator&) {
    return true;
  }
};

template <class T>
using BigVector = std::vector<T, HugePageAllocator<T>>;

}  // namespace gpf
