#pragma once
// A mutex with priority inheritance, for state that a device thread shares with the control
// loop. With `--realtime` the control thread runs SCHED_FIFO while the device threads run at
// normal priority; if a device thread is preempted (by a build, a browser, the planner) while
// it holds the lock, a plain mutex leaves the control cycle waiting for as long as the
// scheduler likes (priority inversion, the Mars Pathfinder bug). With PTHREAD_PRIO_INHERIT the
// kernel runs the holder at the waiter's priority until it unlocks. Uncontended locking stays
// a user-space atomic, as with std::mutex.
//
// Meets the Lockable requirements (std::lock_guard, std::unique_lock, std::scoped_lock,
// std::condition_variable_any).

#include <pthread.h>

#include <system_error>

namespace safenav::hardware {

class PriorityInheritanceMutex {
 public:
  PriorityInheritanceMutex() {
    pthread_mutexattr_t attributes;
    pthread_mutexattr_init(&attributes);
    int error = pthread_mutexattr_setprotocol(&attributes, PTHREAD_PRIO_INHERIT);
    if (error == 0) error = pthread_mutex_init(&mutex_, &attributes);
    pthread_mutexattr_destroy(&attributes);
    if (error != 0) {
      throw std::system_error(error, std::generic_category(),
                              "priority-inheritance mutex could not be created");
    }
  }
  ~PriorityInheritanceMutex() { pthread_mutex_destroy(&mutex_); }
  PriorityInheritanceMutex(const PriorityInheritanceMutex&) = delete;
  PriorityInheritanceMutex& operator=(const PriorityInheritanceMutex&) = delete;

  void lock() {
    // Fails only for misuse (EDEADLK is not reported by a default-type mutex) or when the
    // kernel lacks PI futexes, which Linux has had since 2.6.18.
    const int error = pthread_mutex_lock(&mutex_);
    if (error != 0) throw std::system_error(error, std::generic_category(), "mutex lock");
  }
  bool try_lock() { return pthread_mutex_trylock(&mutex_) == 0; }
  void unlock() { pthread_mutex_unlock(&mutex_); }

 private:
  pthread_mutex_t mutex_;
};

}  // namespace safenav::hardware
