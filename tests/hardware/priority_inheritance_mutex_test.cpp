// hardware/priority_inheritance_mutex.hpp. The oracle for inheritance is the kernel: while a
// SCHED_FIFO thread waits for the lock, /proc reports the normal-priority holder at the
// waiter's real-time priority; with a plain std::mutex it stays where it was.

#include "hardware/priority_inheritance_mutex.hpp"

#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <fstream>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>

namespace safenav::hardware {
namespace {

using namespace std::chrono_literals;

/// Field 18 of /proc/self/task/<tid>/stat: the kernel's effective priority of the thread
/// (20 + nice for normal threads, -1 - rt_priority for real-time ones, boosts included).
int kernel_priority(pid_t tid) {
  std::ifstream in("/proc/self/task/" + std::to_string(tid) + "/stat");
  std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::istringstream fields(stat.substr(stat.rfind(')') + 2));  // after "tid (comm) "
  std::string field;
  for (int k = 3; k <= 18; ++k) fields >> field;  // fields 3 (state) .. 18 (priority)
  return std::stoi(field);
}

bool can_use_sched_fifo() {
  bool granted = false;
  std::thread probe([&] {
    sched_param p{};
    p.sched_priority = 10;
    granted = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p) == 0;
  });
  probe.join();
  return granted;
}

/// Holds `mutex` on a normal thread while a SCHED_FIFO priority-10 thread waits for it; returns
/// the holder's kernel priority once the waiter is blocked (or after 10 s), then releases.
template <class Mutex>
int holder_priority_while_a_real_time_thread_waits(Mutex& mutex) {
  std::atomic<pid_t> holder_tid{0};
  std::atomic<bool> release{false};
  std::atomic<bool> waiter_started{false};
  std::thread holder([&] {
    std::lock_guard lock(mutex);
    holder_tid = static_cast<pid_t>(syscall(SYS_gettid));
    while (!release) std::this_thread::sleep_for(1ms);
  });
  while (holder_tid == 0) std::this_thread::sleep_for(1ms);
  const int before = kernel_priority(holder_tid);
  std::thread waiter([&] {
    sched_param p{};
    p.sched_priority = 10;
    pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
    waiter_started = true;
    std::lock_guard lock(mutex);
  });
  while (!waiter_started) std::this_thread::sleep_for(1ms);
  // Wait for the boost to show (it does as soon as the waiter blocks in the kernel), but give
  // a plain mutex 200 ms to show that it never does.
  int during = before;
  const auto deadline = std::chrono::steady_clock::now() + 200ms;
  while (std::chrono::steady_clock::now() < deadline && during == before) {
    std::this_thread::sleep_for(1ms);
    during = kernel_priority(holder_tid);
  }
  release = true;
  holder.join();
  waiter.join();
  return during;
}

TEST(PriorityInheritanceMutex, HolderRunsAtTheWaitersRealTimePriority) {
  if (!can_use_sched_fifo()) GTEST_SKIP() << "this process may not use SCHED_FIFO";
  PriorityInheritanceMutex mutex;
  // rt_priority 10 shows as -1 - 10.
  EXPECT_EQ(holder_priority_while_a_real_time_thread_waits(mutex), -11);
}

TEST(PriorityInheritanceMutex, APlainMutexLeavesTheHolderAtNormalPriority) {
  // The control experiment: the same scenario without inheritance is not boosted, so the test
  // above measures the protocol, not the scenario.
  if (!can_use_sched_fifo()) GTEST_SKIP() << "this process may not use SCHED_FIFO";
  std::mutex mutex;
  EXPECT_GE(holder_priority_while_a_real_time_thread_waits(mutex), 0);
}

TEST(PriorityInheritanceMutex, ExcludesAndTryLockFailsWhileHeld) {
  PriorityInheritanceMutex mutex;
  std::unique_lock lock(mutex);
  bool other_got_it = true;
  std::thread other([&] {
    other_got_it = mutex.try_lock();
    if (other_got_it) mutex.unlock();
  });
  other.join();
  EXPECT_FALSE(other_got_it);
  lock.unlock();
  EXPECT_TRUE(mutex.try_lock());
  mutex.unlock();
}

TEST(PriorityInheritanceMutex, WorksWithConditionVariableAny) {
  PriorityInheritanceMutex mutex;
  std::condition_variable_any ready;
  int value = 0;
  std::thread producer([&] {
    std::lock_guard lock(mutex);
    value = 42;
    ready.notify_all();
  });
  {
    std::unique_lock lock(mutex);
    ASSERT_TRUE(ready.wait_for(lock, 10s, [&] { return value == 42; }));
  }
  producer.join();
  // A wait that times out returns with the lock held again.
  std::unique_lock lock(mutex);
  EXPECT_FALSE(ready.wait_for(lock, 1ms, [] { return false; }));
  EXPECT_TRUE(lock.owns_lock());
}

}  // namespace
}  // namespace safenav::hardware
