#pragma once
// Hand-off primitives between the control thread and the others. The control thread only ever
// uses the try_ forms, so it never waits on a lock another thread holds; the storage is fixed
// at construction, so hand-off does not allocate.

#include <array>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <optional>

namespace safenav::server {

/// A bounded FIFO of T guarded by one mutex. Producers may block briefly (they are not the
/// control thread); the control thread drains with try_pop().
template <class T, std::size_t N>
class BoundedQueue {
 public:
  /// Appends `value`; false if the queue is full (the caller reports "busy").
  bool push(T value) {
    std::lock_guard lock(mutex_);
    return push_locked(std::move(value));
  }
  /// Appends without waiting: false if the lock is taken or the queue is full.
  bool try_push(T value) {
    std::unique_lock lock(mutex_, std::try_to_lock);
    return lock.owns_lock() && push_locked(std::move(value));
  }
  /// Removes the oldest entry into `*out` without waiting; false if none or the lock is taken.
  bool try_pop(T* out) {
    std::unique_lock lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock() || size_ == 0) return false;
    pop_locked(out);
    return true;
  }
  /// Removes the oldest entry, waiting for the lock (not for the control thread).
  bool pop(T* out) {
    std::lock_guard lock(mutex_);
    if (size_ == 0) return false;
    pop_locked(out);
    return true;
  }

 private:
  bool push_locked(T value) {
    if (size_ == N) return false;
    items_[(head_ + size_) % N] = std::move(value);
    ++size_;
    return true;
  }
  void pop_locked(T* out) {
    *out = std::move(items_[head_]);
    head_ = (head_ + 1) % N;
    --size_;
  }

  std::mutex mutex_;
  std::array<T, N> items_{};  // GUARDED_BY(mutex_)
  std::size_t head_{0};       // GUARDED_BY(mutex_)
  std::size_t size_{0};       // GUARDED_BY(mutex_)
};

/// The newest value of T with a sequence number; readers copy it out when it changed.
template <class T>
class LatestSlot {
 public:
  /// Publishes without waiting; false (value dropped, the next one will do) if a reader holds
  /// the lock right now.
  bool try_publish(const T& value) {
    std::unique_lock lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock()) return false;
    value_ = value;
    ++seq_;
    return true;
  }
  void publish(const T& value) {
    std::lock_guard lock(mutex_);
    value_ = value;
    ++seq_;
  }
  /// Copies the value into `*out` if it is newer than `*seen`; updates `*seen`.
  bool read_if_newer(std::uint64_t* seen, T* out) const {
    std::lock_guard lock(mutex_);
    if (seq_ == *seen) return false;
    *out = value_;
    *seen = seq_;
    return true;
  }
  std::uint64_t seq() const {
    std::lock_guard lock(mutex_);
    return seq_;
  }

 private:
  mutable std::mutex mutex_;
  T value_{};             // GUARDED_BY(mutex_)
  std::uint64_t seq_{0};  // GUARDED_BY(mutex_)
};

}  // namespace safenav::server
