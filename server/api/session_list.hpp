#pragma once
// The session list of an lws WebSocket server (safenav.v1, Foxglove, replay). Each connection's
// session is created at LWS_CALLBACK_ESTABLISHED, kept in its server's list and pointed at from
// the connection's per-session storage; at LWS_CALLBACK_CLOSED all three go together, in one
// place, so no server can leave a dangling pointer in one of them. lws thread only.

#include <algorithm>
#include <vector>

namespace safenav::server {

/// LWS_CALLBACK_CLOSED: calls `on_close(session)` (release what the session holds elsewhere,
/// log it), then takes the session out of `sessions`, frees it and clears `slot` (the pointer in
/// the connection's lws storage) so that no later callback finds it. A connection that never
/// got a session (`slot` null) is left alone. Returns 0, the callback's answer.
template <typename Session, typename OnClose>
int close_session(std::vector<Session*>& sessions, Session*& slot, OnClose on_close) {
  if (slot == nullptr) return 0;
  on_close(*slot);
  sessions.erase(std::remove(sessions.begin(), sessions.end(), slot), sessions.end());
  delete slot;
  slot = nullptr;
  return 0;
}

template <typename Session>
int close_session(std::vector<Session*>& sessions, Session*& slot) {
  return close_session(sessions, slot, [](Session&) {});
}

}  // namespace safenav::server
