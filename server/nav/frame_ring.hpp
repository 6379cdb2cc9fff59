#pragma once
// Every control cycle's TelemetryFrame, handed from the control thread to one consumer (the
// MCAP recorder's thread) without waiting and without allocating: a single-producer,
// single-consumer ring of frames whose storage is allocated once, at construction. The
// LatestSlot the network thread reads keeps only the newest frame; this ring keeps them all, so
// a recording has one frame per cycle whatever the network thread is doing.
//
// The producer (control thread) calls try_push only while enabled(); a full ring drops the
// frame and counts it (the recorder fell behind by `capacity` cycles). One consumer at a time:
// a recording stops (joins its thread) before the next one starts.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>

#include "server/protocol/telemetry.hpp"

namespace safenav::server {

class FrameRing {
 public:
  /// capacity >= 2 frames (40 Hz: 128 frames = 3.2 s of slack for the consumer).
  explicit FrameRing(std::size_t capacity = 128)
      : capacity_(capacity < 2 ? 2 : capacity),
        slots_(std::make_unique<TelemetryFrame[]>(capacity_)) {}
  FrameRing(const FrameRing&) = delete;
  FrameRing& operator=(const FrameRing&) = delete;

  /// Consumer side: frames are accepted from now on (enable) or no longer (disable). Enabling
  /// forgets frames a previous consumer left behind and resets the counters.
  void enable() {
    head_.store(tail_.load(std::memory_order_acquire), std::memory_order_release);
    pushed_.store(0, std::memory_order_relaxed);
    dropped_.store(0, std::memory_order_relaxed);
    enabled_.store(true, std::memory_order_release);
  }
  void disable() { enabled_.store(false, std::memory_order_release); }
  bool enabled() const { return enabled_.load(std::memory_order_acquire); }

  /// Producer (control thread): copies `frame` into the next free slot; false (dropped,
  /// counted) when the ring is full. Wait-free, no allocation.
  bool try_push(const TelemetryFrame& frame) {
    const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
    if (tail - head_.load(std::memory_order_acquire) >= capacity_) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    slots_[tail % capacity_] = frame;
    tail_.store(tail + 1, std::memory_order_release);
    pushed_.fetch_add(1, std::memory_order_relaxed);
    return true;
  }

  /// Consumer: copies the oldest frame into `*out`; false if there is none.
  bool pop(TelemetryFrame* out) {
    const std::uint64_t head = head_.load(std::memory_order_relaxed);
    if (head == tail_.load(std::memory_order_acquire)) return false;
    *out = slots_[head % capacity_];
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  std::size_t capacity() const { return capacity_; }
  /// Since the last enable(): frames accepted, frames dropped because the ring was full.
  std::uint64_t pushed() const { return pushed_.load(std::memory_order_relaxed); }
  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }

 private:
  const std::size_t capacity_;
  std::unique_ptr<TelemetryFrame[]> slots_;
  std::atomic<std::uint64_t> head_{0};  ///< next slot to read (consumer)
  std::atomic<std::uint64_t> tail_{0};  ///< next slot to write (producer)
  std::atomic<bool> enabled_{false};
  std::atomic<std::uint64_t> pushed_{0};
  std::atomic<std::uint64_t> dropped_{0};
};

}  // namespace safenav::server
