#pragma once
// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320, initial and final value 0xFFFFFFFF),
// the checksum the MCAP specification uses for chunks, the data section and the summary.
// Incremental: crc32_update(crc32_update(kCrc32Init, a), b) == crc of a then b.

#include <cstddef>
#include <cstdint>

namespace safenav::recording {

inline constexpr std::uint32_t kCrc32Init = 0xFFFFFFFFu;

/// Folds `size` bytes into a running state (start from kCrc32Init).
std::uint32_t crc32_update(std::uint32_t state, const void* data, std::size_t size);
/// The checksum of a running state.
inline std::uint32_t crc32_final(std::uint32_t state) { return state ^ 0xFFFFFFFFu; }
/// The checksum of one buffer.
inline std::uint32_t crc32(const void* data, std::size_t size) {
  return crc32_final(crc32_update(kCrc32Init, data, size));
}

}  // namespace safenav::recording
