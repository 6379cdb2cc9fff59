#pragma once
// The audit trail: every command and parameter change, accepted or refused, with who asked
// (principal, session, peer address), when (UTC and monotonic), what (op, old and new values)
// and the outcome with its reason. Written through the run log as records of type "audit" and
// kept in a small in-memory window for queries (tests, a future /api/v1/audit).

#include <cstddef>
#include <deque>
#include <filesystem>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "server/logging/iso_time.hpp"
#include "server/logging/run_log.hpp"

namespace safenav::logging {

/// One audited decision.
struct AuditEntry {
  std::string principal;     ///< authenticated name; "" if the session had not authenticated
  std::string session;       ///< server-side session id
  std::string peer;          ///< remote address "ip:port" as the socket reported it
  std::string op;            ///< API op ("goal", "set_params", "lease_acquire", ...)
  nlohmann::json old_value;  ///< value before (e.g. the changed parameters), null if none
  nlohmann::json new_value;  ///< requested value (e.g. the goal pose), null if none
  bool accepted{false};
  std::string reason;  ///< why refused (the message sent to the client), or a note
  RecordTime time{};   ///< stamped by AuditLog::record if left default
};

/// Largest old or new value written as is [bytes of JSON]; a bigger one is replaced by
/// {"truncated": true, "bytes": N, "prefix": "<first kAuditPrefixBytes of its JSON>"} so one
/// client cannot push 64 KB per refused message into the log (issue #16).
inline constexpr std::size_t kMaxAuditValueBytes = 1024;
inline constexpr std::size_t kAuditPrefixBytes = 128;
/// Longest reason written [bytes]; longer ones are cut (with "...").
inline constexpr std::size_t kMaxAuditReasonBytes = 512;

/// The record's JSON (type "audit" fields; the run log adds seq/t/mono/type).
nlohmann::json audit_to_json(const AuditEntry& entry);

/// Back from a run-log line of type "audit"; throws std::invalid_argument if it is not one.
AuditEntry audit_from_json(const nlohmann::json& record);

/// The audit log. Thread-safe.
class AuditLog {
 public:
  /// `run_log` may be null (in-memory only, for tests); it must outlive this object.
  explicit AuditLog(RunLog* run_log, std::size_t keep_recent = 512);

  /// Stamps the time (if unset), bounds the values and the reason (kMaxAuditValueBytes,
  /// kMaxAuditReasonBytes), writes the entry as a critical run-log record, remembers it.
  void record(AuditEntry entry);

  /// The remembered entries (newest last) that satisfy `filter` (all if empty).
  std::vector<AuditEntry> query(const std::function<bool(const AuditEntry&)>& filter = {}) const;

 private:
  RunLog* run_log_;
  std::size_t keep_recent_;
  mutable std::mutex mutex_;
  std::deque<AuditEntry> recent_;
};

/// Every audit entry in the run-log files of `directory`, oldest first.
std::vector<AuditEntry> read_audit_entries(const std::filesystem::path& directory,
                                           std::string_view base_name = "run");

}  // namespace safenav::logging
