#include "server/nav/realtime.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace safenav::server {
namespace {
std::string why(int err) {
  if (err == EPERM)
    return "not permitted (needs CAP_SYS_NICE or RLIMIT_RTPRIO; see docs/safety.md)";
  return std::strerror(err);
}
}  // namespace

void validate(const RealtimeConfig& config) {
  if (config.priority < 1 || config.priority > 99) {
    throw std::invalid_argument("realtime.priority = " + std::to_string(config.priority) +
                                " is invalid: must be an integer in 1..99 (SCHED_FIFO)");
  }
}

RealtimeOutcome make_current_thread_realtime(const RealtimeConfig& config) {
  RealtimeOutcome out;
  if (!config.enabled) {
    out.summary = "off (normal scheduling; --realtime enables SCHED_FIFO)";
    return out;
  }
  sched_param param{};
  param.sched_priority = config.priority;
  const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
  out.scheduling = err == 0;
  std::string sched = out.scheduling
                          ? "SCHED_FIFO priority " + std::to_string(config.priority)
                          : "SCHED_FIFO refused: " + why(err) + "; running with normal scheduling";
  std::string memory = "memory not locked (disabled)";
  if (config.lock_memory) {
    // MCL_FUTURE too: buffers the planner or the lws thread map later are locked as well, so the
    // control thread never takes a major fault on memory it shares with them.
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      out.memory_locked = true;
      memory = "memory locked";
    } else {
      const int merr = errno;
      memory = "mlockall refused: " +
               (merr == EPERM || merr == ENOMEM
                    ? std::string("not permitted (needs CAP_IPC_LOCK or a larger RLIMIT_MEMLOCK)")
                    : std::string(std::strerror(merr)));
    }
  }
  out.summary = sched + ", " + memory;
  return out;
}

}  // namespace safenav::server
