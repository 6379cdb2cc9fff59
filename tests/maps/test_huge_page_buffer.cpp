// HugePageBuffer: the laser's distance-field storage (maps/huge_page_buffer.hpp).

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <utility>

#include "maps/huge_page_buffer.hpp"

namespace safenav::maps {
namespace {

/// AnonHugePages of this process [kB] from /proc/self/smaps_rollup, or -1 if unreadable.
long anon_huge_kb() {
  std::ifstream in("/proc/self/smaps_rollup");
  std::string line;
  while (std::getline(in, line)) {
    long kb = 0;
    if (std::sscanf(line.c_str(), "AnonHugePages: %ld kB", &kb) == 1) return kb;
  }
  return -1;
}

/// The kernel's THP mode, e.g. "always [madvise] never", or "" where there is none.
std::string thp_mode() {
  std::ifstream in("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string mode;
  std::getline(in, mode);
  return mode;
}

TEST(HugePageBuffer, IsZeroFilledAlignedAndWritable) {
  const std::size_t size = 5 * HugePageBuffer::kHugePage / 2 + 17;
  HugePageBuffer b(size);
  ASSERT_NE(b.data(), nullptr);
  EXPECT_EQ(b.size(), size);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(b.data()) % HugePageBuffer::kHugePage, 0u);
  for (std::size_t i = 0; i < size; i += 4093) EXPECT_EQ(b[i], 0) << i;
  EXPECT_EQ(b[size - 1], 0);
  b[0] = 7;
  b[size - 1] = 255;
  const HugePageBuffer moved = std::move(b);
  EXPECT_EQ(moved[0], 7);
  EXPECT_EQ(moved[size - 1], 255);
  EXPECT_EQ(moved.size(), size);
}

TEST(HugePageBuffer, EmptyHoldsNothing) {
  const HugePageBuffer b(0);
  EXPECT_EQ(b.data(), nullptr);
  EXPECT_EQ(b.size(), 0u);
  EXPECT_EQ(HugePageBuffer().size(), 0u);
}

TEST(HugePageBuffer, GetsHugePagesWhereTheKernelOffersThem) {
  const std::string mode = thp_mode();
  if (mode.find("[always]") == std::string::npos && mode.find("[madvise]") == std::string::npos) {
    GTEST_SKIP() << "transparent huge pages are off here (" << mode << ")";
  }
  const long before = anon_huge_kb();
  if (before < 0) GTEST_SKIP() << "no /proc/self/smaps_rollup";
  const HugePageBuffer b(8 * HugePageBuffer::kHugePage);
  const long after = anon_huge_kb();
  // The kernel may lack free 2 MiB blocks at this moment; it must grant at least one of eight.
  EXPECT_GE(after - before, 2048) << "THP mode " << mode << ": AnonHugePages " << before << " -> "
                                  << after << " kB";
}

}  // namespace
}  // namespace safenav::maps
