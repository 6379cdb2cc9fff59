#include "server/api/request_headers.hpp"

#include <string>

namespace safenav::server {

security::HeaderField read_header(lws* wsi, lws_token_indexes token) {
  // lws counts a header sent twice as fragments of one; a repeated Origin or Host then reads
  // as "a, b", which no check accepts.
  const int total = lws_hdr_total_length(wsi, token);
  if (total <= 0) return security::HeaderField::absent();  // (an empty value reads as absent)
  if (total > kMaxCheckedHeaderBytes) return security::HeaderField::unreadable();
  std::string value(static_cast<std::size_t>(total) + 1, '\0');
  const int n = lws_hdr_copy(wsi, value.data(), total + 1, token);
  if (n < 0 || n > total) return security::HeaderField::unreadable();
  value.resize(static_cast<std::size_t>(n));
  return security::HeaderField::of(value);
}

}  // namespace safenav::server
