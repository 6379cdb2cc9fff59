#pragma once
// The velocity commands in flight between the host and the base's velocity loop: each is
// applied `delay` seconds after it was sent. A fixed-capacity ring, so that set_command() on the
// control path never allocates.

#include <cstddef>
#include <vector>

#include "hardware/mobile_base.hpp"

namespace safenav::hardware::sim {

struct TimedCommand {
  double sent{0.0};  ///< [s] world time of set_command()
  Twist2 command;
};

class CommandFifo {
 public:
  /// Room for 1024 commands: 1 kHz for a 1 s delay, the largest validate() allows.
  static constexpr std::size_t kCapacity = 1024;

  CommandFifo() : ring_(kCapacity) {}

  /// Queues `c`. When full, `c` replaces the newest queued command (which is then never applied;
  /// counted in coalesced()): the base would see the newer one within a millisecond anyway.
  void push(const TimedCommand& c) {
    if (size_ == kCapacity) {
      ring_[(head_ + size_ - 1) % kCapacity] = c;
      ++coalesced_;
      return;
    }
    ring_[(head_ + size_) % kCapacity] = c;
    ++size_;
  }
  bool empty() const { return size_ == 0; }
  std::size_t size() const { return size_; }
  const TimedCommand& front() const { return ring_[head_]; }
  /// The i-th oldest queued command (0 = front()).
  const TimedCommand& at(std::size_t i) const { return ring_[(head_ + i) % kCapacity]; }
  void pop() {
    head_ = (head_ + 1) % kCapacity;
    --size_;
  }
  void clear() { head_ = size_ = 0; }
  std::size_t coalesced() const { return coalesced_; }

 private:
  std::vector<TimedCommand> ring_;
  std::size_t head_{0}, size_{0}, coalesced_{0};
};

}  // namespace safenav::hardware::sim
