#include "server/api/refusal_ledger.hpp"

namespace safenav::server {

void RefusalLedger::accepted(std::string_view session) {
  if (auto it = in_a_row_.find(session); it != in_a_row_.end()) in_a_row_.erase(it);
}

bool RefusalLedger::refused(std::string_view session) {
  auto it = in_a_row_.find(session);
  if (it == in_a_row_.end()) it = in_a_row_.emplace(std::string(session), 0).first;
  return ++it->second == kMaxRefusalsInARow;
}

void RefusalLedger::count(std::string_view session, std::string_view peer, std::string_view what) {
  std::string key(session);
  key.push_back('\n');
  key.append(peer);
  key.push_back('\n');
  key.append(what);
  auto it = pending_.find(key);
  if (it == pending_.end()) {
    it = pending_
             .emplace(key, Summary{std::string(session), std::string(peer), std::string(what), 0})
             .first;
  }
  ++it->second.count;
}

std::vector<RefusalLedger::Summary> RefusalLedger::take() {
  std::vector<Summary> out;
  for (auto& [key, summary] : pending_) out.push_back(std::move(summary));
  pending_.clear();
  return out;
}

std::vector<RefusalLedger::Summary> RefusalLedger::closed(std::string_view session) {
  accepted(session);
  std::vector<Summary> out;
  for (auto it = pending_.begin(); it != pending_.end();) {
    if (it->second.session == session) {
      out.push_back(std::move(it->second));
      it = pending_.erase(it);
    } else {
      ++it;
    }
  }
  return out;
}

}  // namespace safenav::server
