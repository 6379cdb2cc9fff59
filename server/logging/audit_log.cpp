#include "server/logging/audit_log.hpp"

#include <cmath>
#include <stdexcept>

namespace safenav::logging {

using nlohmann::json;

json audit_to_json(const AuditEntry& e) {
  return json{{"who", {{"principal", e.principal}, {"session", e.session}, {"peer", e.peer}}},
              {"op", e.op},
              {"old", e.old_value},
              {"new", e.new_value},
              {"accepted", e.accepted},
              {"reason", e.reason}};
}

AuditEntry audit_from_json(const json& record) {
  if (!record.is_object() || record.value("type", "") != "audit") {
    throw std::invalid_argument("record is not of type \"audit\"");
  }
  try {
    AuditEntry e;
    const json& who = record.at("who");
    e.principal = who.at("principal").get<std::string>();
    e.session = who.at("session").get<std::string>();
    e.peer = who.at("peer").get<std::string>();
    e.op = record.at("op").get<std::string>();
    e.old_value = record.at("old");
    e.new_value = record.at("new");
    e.accepted = record.at("accepted").get<bool>();
    e.reason = record.at("reason").get<std::string>();
    // The envelope's times are the entry's (AuditLog passes them to the run log).
    const double mono = record.at("mono").get<double>();
    if (std::isfinite(mono)) {
      e.time.mono = std::chrono::steady_clock::time_point(
          std::chrono::duration_cast<std::chrono::steady_clock::duration>(
              std::chrono::duration<double>(mono)));
    }
    return e;
  } catch (const json::exception& ex) {
    throw std::invalid_argument(std::string("audit record is malformed: ") + ex.what());
  }
}

namespace {

void bound_value(json* value) {
  if (value->is_null()) return;
  const std::string text = value->dump(-1, ' ', false, json::error_handler_t::replace);
  if (text.size() <= kMaxAuditValueBytes) return;
  // Cut on a UTF-8 character boundary so the prefix stays valid text.
  std::size_t cut = kAuditPrefixBytes;
  while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;
  *value = json{{"truncated", true}, {"bytes", text.size()}, {"prefix", text.substr(0, cut)}};
}

void bound_reason(std::string* reason) {
  if (reason->size() <= kMaxAuditReasonBytes) return;
  std::size_t cut = kMaxAuditReasonBytes - 3;
  while (cut > 0 && (static_cast<unsigned char>((*reason)[cut]) & 0xC0) == 0x80) --cut;
  reason->resize(cut);
  reason->append("...");
}

}  // namespace

AuditLog::AuditLog(RunLog* run_log, std::size_t keep_recent)
    : run_log_(run_log), keep_recent_(keep_recent) {}

void AuditLog::record(AuditEntry entry) {
  if (entry.time.utc == std::chrono::system_clock::time_point{} &&
      entry.time.mono == std::chrono::steady_clock::time_point{}) {
    entry.time = RecordTime::now();
  }
  bound_value(&entry.old_value);
  bound_value(&entry.new_value);
  bound_reason(&entry.reason);
  if (run_log_ != nullptr) {
    run_log_->append("audit", audit_to_json(entry), RecordPriority::critical, entry.time);
  }
  std::lock_guard lock(mutex_);
  recent_.push_back(std::move(entry));
  while (recent_.size() > keep_recent_) recent_.pop_front();
}

std::vector<AuditEntry> AuditLog::query(
    const std::function<bool(const AuditEntry&)>& filter) const {
  std::lock_guard lock(mutex_);
  std::vector<AuditEntry> out;
  for (const AuditEntry& e : recent_) {
    if (!filter || filter(e)) out.push_back(e);
  }
  return out;
}

std::vector<AuditEntry> read_audit_entries(const std::filesystem::path& directory,
                                           std::string_view base_name) {
  std::vector<AuditEntry> out;
  for (const auto& file : list_run_log_files(directory, base_name)) {
    for (const json& record : read_run_log_file(file)) {
      if (record.is_object() && record.value("type", "") == "audit") {
        out.push_back(audit_from_json(record));
      }
    }
  }
  return out;
}

}  // namespace safenav::logging
