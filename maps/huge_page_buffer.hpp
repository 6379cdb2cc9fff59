#pragma once
// A fixed-size byte buffer backed, where the kernel allows, by transparent huge pages.
//
// The simulated laser reads its distance field at scattered places: from a cold pose nearly
// every sphere step of a 4000 x 4000 map is a cache miss, and with 4 KiB pages most are a TLB
// miss too, whose page walk is a second dependent memory access. The field's 16 MiB fit in
// eight 2 MiB pages, which the TLB holds at once. Linux gives an anonymous region huge pages
// when it is 2 MiB aligned and advised with MADV_HUGEPAGE before its first touch
// (transparent_hugepage = madvise, as Debian ships it); elsewhere the advice is ignored and the
// buffer is an ordinary aligned allocation.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <new>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace safenav::maps {

class HugePageBuffer {
 public:
  static constexpr std::size_t kHugePage = std::size_t{2} << 20;

  HugePageBuffer() = default;
  /// `size` bytes, zero-filled (the first touch, after the advice). Throws std::bad_alloc.
  explicit HugePageBuffer(std::size_t size) : size_(size) {
    if (size == 0) return;
    const std::size_t rounded = (size + kHugePage - 1) / kHugePage * kHugePage;
    void* p = std::aligned_alloc(kHugePage, rounded);
    if (p == nullptr) throw std::bad_alloc();
    data_.reset(static_cast<std::uint8_t*>(p));
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    // Advice only: without huge pages the buffer works the same, just with more TLB misses.
    (void)madvise(p, rounded, MADV_HUGEPAGE);
#endif
    for (std::size_t i = 0; i < rounded; ++i) data_.get()[i] = 0;
  }

  std::uint8_t* data() { return data_.get(); }
  const std::uint8_t* data() const { return data_.get(); }
  std::size_t size() const { return size_; }
  std::uint8_t& operator[](std::size_t i) { return data_.get()[i]; }
  std::uint8_t operator[](std::size_t i) const { return data_.get()[i]; }

 private:
  struct Free {
    void operator()(std::uint8_t* p) const { std::free(p); }
  };
  std::unique_ptr<std::uint8_t[], Free> data_;
  std::size_t size_{0};
};

}  // namespace safenav::maps
