#pragma once
// Large byte buffers (volumes, their texels) backed by transparent huge pages. On these machines a
// first touch of a 4 KiB page costs ~16 us (measured: 105k page faults were 1.7 s of opening a
// 200 MB file); 2 MiB pages cut the faults 512-fold. Small buffers use the ordinary allocator.

#include <sys/mman.h>

#include <cstddef>
#include <new>
#include <vector>

namespace interfero {

template <class T>
struct HugePageAllocator {
  using value_type = T;
  static constexpr size_t kHuge = size_t(2) << 20;
  static constexpr size_t kThreshold = size_t(4) << 20;  // below this, faults are few anyway

  HugePageAllocator() = default;
  template <class U>
  HugePageAllocator(const HugePageAllocator<U>&) {}

  T* allocate(size_t n) {
    const size_t bytes = n * sizeof(T);
    if (bytes < kThreshold) return static_cast<T*>(::operator new(bytes));
    const size_t rounded = (bytes + kHuge - 1) / kHuge * kHuge;
    void* p = mmap(nullptr, rounded, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED) throw std::bad_alloc();
    madvise(p, rounded, MADV_HUGEPAGE);  // a hint: without THP the buffer still works
    return static_cast<T*>(p);
  }
  void deallocate(T* p, size_t n) {
    const size_t bytes = n * sizeof(T);
    if (bytes < kThreshold) {
      ::operator delete(p);
      return;
    }
    munmap(p, (bytes + kHuge - 1) / kHuge * kHuge);
  }
  template <class U>
  bool operator==(const HugePageAllocator<U>&) const {
    return true;
  }
};

using ByteBuffer = std::vector<std::byte, HugePageAllocator<std::byte>>;

}  // namespace interfero
