#include "server/api/file_mount.hpp"

#include <cstring>

namespace safenav::server {

lws_http_mount file_mount(const char* mountpoint, const std::string& origin) {
  lws_http_mount m{};
  m.mountpoint = mountpoint;
  m.mountpoint_len = static_cast<unsigned char>(std::strlen(mountpoint));
  m.origin = origin.c_str();
  m.def = "index.html";
  m.origin_protocol = LWSMPRO_FILE;
  // The UI is developed live: make the browser revalidate instead of caching stale modules.
  m.cache_max_age = 0;
  m.cache_reusable = 0;
  m.cache_revalidate = 1;
  return m;
}

}  // namespace safenav::server
