#pragma once
// The lws mount that serves the web UI's files (live server and replay server alike).

#include <libwebsockets.h>

#include <string>

namespace safenav::server {

/// A file mount of `origin` (a folder; must outlive the mount) at `mountpoint`, index.html by
/// default, revalidated on every load.
lws_http_mount file_mount(const char* mountpoint, const std::string& origin);

}  // namespace safenav::server
