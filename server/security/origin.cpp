#include "server/security/origin.hpp"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <net/if.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <stdexcept>

namespace safenav::security {

namespace {

std::string lower(std::string_view text) {
  std::string out(text);
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) {
    return static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  });
  return out;
}

bool valid_host_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' || c == '.' || c == '_';
}

bool is_wildcard(std::string_view address) {
  return address.empty() || address == "0.0.0.0" || address == "::" || address == "[::]";
}

// "[" + text + "]", built by appending (GCC 12 warns falsely, -Wrestrict, on "[" + string).
std::string bracketed(std::string_view text) {
  std::string out = "[";
  out.append(text);
  out.push_back(']');
  return out;
}

std::string bracket_if_ipv6(const std::string& host) {
  return host.find(':') != std::string::npos && host.front() != '[' ? bracketed(host) : host;
}

// Numeric addresses of this machine's interfaces that are up (for wildcard listens).
std::vector<std::string> interface_addresses() {
  std::vector<std::string> out;
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return out;
  for (ifaddrs* it = list; it != nullptr; it = it->ifa_next) {
    if (it->ifa_addr == nullptr || (it->ifa_flags & IFF_UP) == 0) continue;
    char text[INET6_ADDRSTRLEN] = {};
    if (it->ifa_addr->sa_family == AF_INET) {
      inet_ntop(AF_INET, &reinterpret_cast<sockaddr_in*>(it->ifa_addr)->sin_addr, text,
                sizeof text);
      out.emplace_back(text);
    } else if (it->ifa_addr->sa_family == AF_INET6) {
      const auto* a6 = reinterpret_cast<sockaddr_in6*>(it->ifa_addr);
      if (IN6_IS_ADDR_LINKLOCAL(&a6->sin6_addr)) continue;  // needs a zone id; browsers vary
      inet_ntop(AF_INET6, &a6->sin6_addr, text, sizeof text);
      out.push_back(bracketed(text));
    }
  }
  freeifaddrs(list);
  return out;
}

}  // namespace

std::string Origin::to_string() const { return scheme + "://" + host + ":" + std::to_string(port); }

std::optional<Origin> parse_origin(std::string_view text) {
  if (text.size() > 512) return std::nullopt;
  const auto sep = text.find("://");
  if (sep == std::string_view::npos) return std::nullopt;
  Origin origin;
  origin.scheme = lower(text.substr(0, sep));
  std::uint16_t default_port = 0;
  if (origin.scheme == "http") {
    default_port = 80;
  } else if (origin.scheme == "https") {
    default_port = 443;
  } else {
    return std::nullopt;
  }
  std::string_view rest = text.substr(sep + 3);
  if (!rest.empty() && rest.back() == '/') rest.remove_suffix(1);  // tolerate "http://h:1/"
  if (rest.empty()) return std::nullopt;
  std::string_view port_text;
  if (rest.front() == '[') {
    const auto close = rest.find(']');
    if (close == std::string_view::npos) return std::nullopt;
    const std::string inner(rest.substr(1, close - 1));
    in6_addr v6{};
    if (inet_pton(AF_INET6, inner.c_str(), &v6) != 1) return std::nullopt;
    char canonical[INET6_ADDRSTRLEN] = {};
    inet_ntop(AF_INET6, &v6, canonical, sizeof canonical);
    origin.host = bracketed(canonical);
    const std::string_view after = rest.substr(close + 1);
    if (!after.empty()) {
      if (after.front() != ':') return std::nullopt;
      port_text = after.substr(1);
      if (port_text.empty()) return std::nullopt;
    }
  } else {
    const auto colon = rest.find(':');
    origin.host = lower(rest.substr(0, colon));
    if (colon != std::string_view::npos) {
      port_text = rest.substr(colon + 1);
      if (port_text.empty()) return std::nullopt;
    }
    // 253 is DNS's limit; it also keeps the canonical form within the 512-character cap, so
    // whatever parses re-serialises to something that parses again.
    if (origin.host.empty() || origin.host.size() > 253 ||
        !std::all_of(origin.host.begin(), origin.host.end(), valid_host_char)) {
      return std::nullopt;
    }
  }
  origin.port = default_port;
  if (!port_text.empty()) {
    unsigned value = 0;
    const auto [end, error] =
        std::from_chars(port_text.data(), port_text.data() + port_text.size(), value);
    if (error != std::errc{} || end != port_text.data() + port_text.size() || value == 0 ||
        value > 65535) {
      return std::nullopt;
    }
    origin.port = static_cast<std::uint16_t>(value);
  }
  return origin;
}

OriginPolicy::OriginPolicy(const std::vector<std::string>& allowed, bool allow_missing)
    : allow_missing_(allow_missing) {
  for (const std::string& entry : allowed) {
    if (entry == "*") {
      allow_any_ = true;
      continue;
    }
    auto origin = parse_origin(entry);
    if (!origin) {
      throw std::invalid_argument("allowed origin '" + entry +
                                  "' is invalid: must be http[s]://host[:port] or *");
    }
    if (std::find(allowed_.begin(), allowed_.end(), *origin) == allowed_.end()) {
      allowed_.push_back(std::move(*origin));
    }
  }
}

OriginPolicy OriginPolicy::defaults_for(std::string_view listen_address, std::uint16_t port,
                                        bool tls, const std::vector<std::string>& extra,
                                        bool allow_missing) {
  if (port == 0) {
    throw std::invalid_argument("origin policy port = 0 is invalid: pass the port actually bound");
  }
  std::vector<std::string> hosts = {"localhost", "127.0.0.1", "[::1]"};
  if (is_wildcard(listen_address)) {
    for (auto& address : interface_addresses()) hosts.push_back(std::move(address));
    char name[256] = {};
    if (gethostname(name, sizeof name - 1) == 0 && name[0] != '\0') hosts.emplace_back(name);
  } else {
    hosts.push_back(bracket_if_ipv6(std::string(listen_address)));
  }
  std::vector<std::string> allowed;
  const std::string scheme = tls ? "https://" : "http://";
  for (const std::string& host : hosts) {
    const std::string entry = scheme + host + ":" + std::to_string(port);
    if (parse_origin(entry)) allowed.push_back(entry);  // skip names that are no valid host
  }
  allowed.insert(allowed.end(), extra.begin(), extra.end());
  return OriginPolicy(allowed, allow_missing);
}

bool OriginPolicy::allows(std::optional<std::string_view> origin_header) const {
  if (!origin_header) return allow_missing_;
  if (allow_any_) return true;
  const auto origin = parse_origin(*origin_header);
  if (!origin) return false;
  return std::find(allowed_.begin(), allowed_.end(), *origin) != allowed_.end();
}

bool OriginPolicy::allows(const HeaderField& origin_header) const {
  switch (origin_header.state) {
    case HeaderField::State::absent:
      return allows(std::nullopt);
    case HeaderField::State::present:
      return allows(std::optional<std::string_view>(origin_header.value));
    case HeaderField::State::unreadable:
      return false;
  }
  return false;
}

bool OriginPolicy::allows_host(const HeaderField& host_header) const {
  if (host_header.state == HeaderField::State::absent) return true;
  if (host_header.state == HeaderField::State::unreadable) return false;
  if (allow_any_) return true;
  const std::string_view host = host_header.value;
  // Host is "host[:port]"; parse it as an origin's authority (same rules: no path, no user
  // info, valid host characters, a port in range).
  if (host.empty() || host.find_first_of("/@?# ") != std::string_view::npos) return false;
  std::string text = "http://";
  text.append(host);
  const auto parsed = parse_origin(text);
  if (!parsed) return false;
  const auto bracket = host.rfind(']');
  const auto colon = host.rfind(':');
  const bool has_port =
      colon != std::string_view::npos && (bracket == std::string_view::npos || colon > bracket);
  return std::any_of(allowed_.begin(), allowed_.end(), [&](const Origin& o) {
    if (o.host != parsed->host) return false;
    const std::uint16_t default_port = o.scheme == "https" ? 443 : 80;
    return o.port == (has_port ? parsed->port : default_port);
  });
}

std::vector<std::string> OriginPolicy::describe() const {
  std::vector<std::string> out;
  if (allow_any_) out.emplace_back("*");
  for (const Origin& o : allowed_) out.push_back(o.to_string());
  return out;
}

}  // namespace safenav::security
