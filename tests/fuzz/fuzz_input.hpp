#pragma once
// Reads typed values off a libFuzzer input, front to back; past the end every value is zero,
// so a short input is still a complete (if dull) case.

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace safenav::fuzz {

struct FuzzInput {
  const std::uint8_t* data;
  std::size_t size;

  template <class T>
  T take() {
    T value{};
    if (size >= sizeof(T)) {
      std::memcpy(&value, data, sizeof(T));
      data += sizeof(T);
      size -= sizeof(T);
    }
    return value;
  }
};

}  // namespace safenav::fuzz
