#pragma once
// The Foxglove WebSocket protocol (subprotocols "foxglove.sdk.v1" and "foxglove.websocket.v1",
// the same protocol under its new and old names) on safenav's port, beside "safenav.v1".
// Runs on the lws thread. What a client gets: serverInfo (capabilities parameters and
// parametersSubscribe), an advertise of the live topics of server/recording/foxglove_schemas.hpp
// (JSON messages, jsonschema schemas), subscribe / unsubscribe, binary MessageData, and
// getParameters / setParameters / subscribeParameterUpdates through the same AccessGate as
// safenav.v1's get_params / set_params (roles, lease rule, validation, audit). Nothing else:
// no client publishing, no services, and in particular no emergency stop (docs/api.md).
//
// Access: the token comes in the URL query (?token=...), since Foxglove clients cannot set
// headers or send an auth message; Origin is checked as for safenav.v1. A client that may not
// watch is told why (status error) and closed.

#include <libwebsockets.h>

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "server/api/ws_server.hpp"

namespace safenav::server {

inline constexpr const char* kFoxgloveSubprotocol = "foxglove.sdk.v1";
inline constexpr const char* kFoxgloveLegacySubprotocol = "foxglove.websocket.v1";

/// The Foxglove side of WsServer::Impl (sessions, encoded-message cache).
struct FoxgloveState;
std::shared_ptr<FoxgloveState> make_foxglove_state();
/// Per-connection storage size lws allocates for a Foxglove protocol.
std::size_t foxglove_pss_size();

/// lws callback of both Foxglove protocol entries.
int foxglove_callback(lws* wsi, lws_callback_reasons reason, void* user, void* in, std::size_t len);

/// From Impl::on_wake (lws thread): new notices (events, params, map) and, if `fresh`, a new
/// telemetry frame in im.frame. Marks what is due per session and asks for writable callbacks.
void foxglove_on_wake(WsServer::Impl& im, const std::vector<std::string>& notices, bool fresh);

}  // namespace safenav::server
