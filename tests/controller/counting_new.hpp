#pragma once
// Replaces the global operator new with one that counts, so a test can assert that a code path
// never touches the heap. Include it from exactly one source file of a test executable.

#include <atomic>
#include <cstdlib>
#include <new>

namespace safenav::testing {
/// Number of operator new calls so far in this process.
inline std::atomic<long> g_allocations{0};
}  // namespace safenav::testing

// None of these is inlined: GCC would otherwise pair the malloc() and free() it sees inside
// them with the operator new/delete at the call sites and warn (-Wmismatched-new-delete) about
// a pairing that is correct here.
[[gnu::noinline]] void* operator new(std::size_t size) {
  safenav::testing::g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept { std::free(p); }
