#pragma once
// Real-time scheduling for the control thread, the way ros2_control and other robot software
// do it: SCHED_FIFO at a fixed priority (so a busy network thread, a build or 200 clients
// cannot preempt a control cycle) and mlockall (so a cycle never waits on a page fault). The
// OS may refuse either (no CAP_SYS_NICE / RLIMIT_RTPRIO, no CAP_IPC_LOCK / RLIMIT_MEMLOCK):
// that is a run-time outcome, logged, and the loop runs on with normal scheduling.

#include <string>

namespace safenav::server {

struct RealtimeConfig {
  bool enabled{false};     ///< off by default: real-time needs privileges and a trusted loop
  int priority{80};        ///< SCHED_FIFO priority, 1..99 (above IRQ threads' 50, like RT apps)
  bool lock_memory{true};  ///< mlockall(MCL_CURRENT | MCL_FUTURE)
};

/// Throws std::invalid_argument naming realtime.priority when it is outside 1..99.
void validate(const RealtimeConfig& config);

/// What the OS granted. `summary` is one human-readable line for the log and /api/v1/health.
struct RealtimeOutcome {
  bool scheduling{false};  ///< SCHED_FIFO in force on the calling thread
  bool memory_locked{false};
  std::string summary;
};

/// Applies `config` to the calling thread (and, for mlockall, the process). Never throws;
/// with config.enabled == false it only reports "off".
RealtimeOutcome make_current_thread_realtime(const RealtimeConfig& config);

}  // namespace safenav::server
