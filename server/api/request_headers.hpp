#pragma once
// Reads request headers off an lws connection for the security checks, telling "absent" from
// "present but unreadable" (a fixed buffer too small for the value made lws_hdr_copy fail,
// and the old code then treated the Origin as absent: issue #16).

#include <libwebsockets.h>

#include "server/security/origin.hpp"

namespace safenav::server {

/// Longest header value read for a security check [bytes]; longer ones are unreadable.
inline constexpr int kMaxCheckedHeaderBytes = 4096;

/// The header `token` of this request: absent, its value, or unreadable.
security::HeaderField read_header(lws* wsi, lws_token_indexes token);

}  // namespace safenav::server
