#pragma once
// Counts refusals so a flood of them costs the audit log a few bounded records instead of one
// record per message (issue #16: one stranger's 986 refused messages/s rolled the whole log
// retention over in 23 s), and tells the gate when a session keeps being refused (to close it).
//
// Thread safety: none; owned by the AccessGate on the lws thread.

#include <chrono>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace safenav::server {

/// A session refused this many messages in a row (none accepted in between) is closed.
inline constexpr std::uint32_t kMaxRefusalsInARow = 500;
/// Aggregate counts are written at most this often (and when their session closes).
inline constexpr std::chrono::seconds kRefusalReportPeriod{1};

class RefusalLedger {
 public:
  /// One aggregate record to write: `count` refusals of kind `what` from `session` at `peer`.
  struct Summary {
    std::string session;
    std::string peer;
    std::string what;  ///< "rate_limited", "unauthenticated_http", ...
    std::uint64_t count{0};
  };

  /// An accepted message of `session`: its run of refusals ends.
  void accepted(std::string_view session);
  /// A refused message; true if the session has now been refused kMaxRefusalsInARow times in a
  /// row (once: the caller closes it).
  bool refused(std::string_view session);
  /// A refusal counted instead of written (kind `what`), to report in the next summary.
  void count(std::string_view session, std::string_view peer, std::string_view what);
  /// Every pending summary (the caller calls this every kRefusalReportPeriod); resets them.
  std::vector<Summary> take();
  /// The session closed: its pending summaries (reported now), and its run is forgotten.
  std::vector<Summary> closed(std::string_view session);

 private:
  std::map<std::string, std::uint32_t, std::less<>> in_a_row_;
  std::map<std::string, Summary, std::less<>> pending_;  // key: session, peer, what
};

}  // namespace safenav::server
