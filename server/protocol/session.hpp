#pragma once
// Who sent a command: the identity the security module (server/security/) will fill in and
// the audit log records. Today every local session is an operator with full rights.

#include <string>

namespace safenav::server {

struct SessionInfo {
  std::string id;                ///< unique per connection, e.g. "s3"; "http" for HTTP requests
  std::string peer;              ///< peer address
  std::string role{"operator"};  ///< viewer | operator | tuner (security module decides)
  std::string transport;         ///< "ws" or "http"
  bool close_requested{false};   ///< the access gate wants this session closed (abuse)
};

}  // namespace safenav::server
