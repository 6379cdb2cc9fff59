#pragma once
// WebSocket Origin check. Browsers send the page's origin with every WebSocket handshake; a
// page from another site (or a DNS-rebinding page that resolves to this robot) would otherwise be
// able to open ws://127.0.0.1:8080/ws in the background and drive the robot, because a loopback
// server without tokens trusts every local connection. Non-browser clients (scripts, the
// mission runner) send no Origin; they are allowed by default and are subject to the tokens.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace safenav::security {

/// A parsed, normalised origin: lower-case scheme and host, explicit port.
struct Origin {
  std::string scheme;  ///< "http" or "https"
  std::string host;    ///< lower case; IPv6 literals keep their brackets: "[::1]"
  std::uint16_t port{0};

  bool operator==(const Origin&) const = default;
  /// "scheme://host:port".
  std::string to_string() const;
};

/// Parses an Origin header value (RFC 6454 serialisation: scheme "://" host [":" port]) or an
/// allowed-origins entry. nullopt for "null", other schemes, paths, user info, bad ports.
std::optional<Origin> parse_origin(std::string_view text);

/// A request header as read off the wire. A header that is present but could not be read
/// (longer than the reader's bound, repeated, split) is `unreadable`, never `absent`: treating
/// it as absent let a 253-character Origin through as "no Origin" (issue #16).
struct HeaderField {
  enum class State { absent, present, unreadable };
  State state{State::absent};
  std::string value;  ///< when present

  static HeaderField absent() { return {}; }
  static HeaderField of(std::string_view v) { return {State::present, std::string(v)}; }
  static HeaderField unreadable() { return {State::unreadable, {}}; }
};

/// Which origins may open a WebSocket or send an HTTP request, and under which Host names the
/// server may be addressed (the DNS-rebinding defence: a rebinding page reaches this server
/// under the attacker's name, which the browser sends as Host).
class OriginPolicy {
 public:
  /// Exactly these origins (each parsed with parse_origin; "*" allows every origin). Throws
  /// std::invalid_argument naming an entry that does not parse.
  explicit OriginPolicy(const std::vector<std::string>& allowed, bool allow_missing = true);

  /// The default for a server listening on `listen_address`:`port`: the page origins that server
  /// itself serves, i.e. localhost / 127.0.0.1 / [::1] and the listen address (for a wildcard
  /// listen, also this machine's interface addresses and host name), on that port, with scheme
  /// https if `tls` else http, plus `extra` entries; `allow_missing` as in the constructor.
  static OriginPolicy defaults_for(std::string_view listen_address, std::uint16_t port, bool tls,
                                   const std::vector<std::string>& extra = {},
                                   bool allow_missing = true);

  /// True if a handshake with this Origin header (nullopt: header absent) may proceed.
  bool allows(std::optional<std::string_view> origin_header) const;
  /// As above; an unreadable header is refused.
  bool allows(const HeaderField& origin_header) const;
  /// True if a request with this Host header may proceed: "host[:port]" naming one of the
  /// allowed origins' hosts on its port (default port of its scheme if none given). An absent
  /// Host is allowed (HTTP/1.0 tools; every browser sends one), an unreadable one refused.
  /// "*" in the allowed origins turns this check off too.
  bool allows_host(const HeaderField& host_header) const;

  /// The allowed origins, normalised (for the start-up banner and docs).
  std::vector<std::string> describe() const;

 private:
  std::vector<Origin> allowed_;
  bool allow_any_{false};
  bool allow_missing_{true};
};

}  // namespace safenav::security
