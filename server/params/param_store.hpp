#pragma once
// The published parameter snapshot. The lws thread validates a whole batch and publishes a
// new immutable ServerParams; the control thread picks it up at the start of a cycle without
// waiting (try_lock) by copying the plain struct, so it never owns, allocates or frees one.

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>

#include "server/params/server_params.hpp"

namespace safenav::server {

class ParamStore {
 public:
  explicit ParamStore(const ServerParams& initial)
      : current_(std::make_shared<const ServerParams>(initial)) {}

  /// Any thread except the control thread: publishes a validated snapshot.
  void publish(const ServerParams& params) {
    auto next = std::make_shared<const ServerParams>(params);
    std::lock_guard lock(mutex_);
    current_.swap(next);
    version_.fetch_add(1);
    // The old snapshot is freed here, on the publishing thread, after the lock is released.
  }
  /// Any thread: the current snapshot (waits for the lock).
  std::shared_ptr<const ServerParams> get() const {
    std::lock_guard lock(mutex_);
    return current_;
  }
  /// Control thread: copies the snapshot into *copy if it changed since *seen, without waiting
  /// (false if unchanged or the lock is taken; the next cycle tries again).
  bool try_get_if_newer(std::uint64_t* seen, ServerParams* copy) const {
    if (version_.load() == *seen) return false;
    std::unique_lock lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock()) return false;
    *copy = *current_;
    *seen = version_.load();
    return true;
  }
  std::uint64_t version() const { return version_.load(); }

 private:
  mutable std::mutex mutex_;
  std::shared_ptr<const ServerParams> current_;  // GUARDED_BY(mutex_)
  std::atomic<std::uint64_t> version_{0};
};

}  // namespace safenav::server
