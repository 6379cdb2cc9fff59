#pragma once
// A SCIP 2.0 client that reads replies by urg_library's rules (UrgNetwork/urg_library,
// current/src/urg_sensor.c, urg_tcpclient.c; the facts, re-implemented for tests, not its code):
//   * tcpclient_readline / serial_readline: a line ends at LF *or* CR; at most BUFFER_SIZE − 1 =
//     71 characters fit (a longer line is split); a timeout with nothing read returns −1.
//   * scip_checksum: (Σ bytes) & 0x3F + 0x30.
//   * scip_response: line 0 must start with the command without its LF (strncmp over
//     write_size − 1); every later non-empty line must end in the sum of the characters before
//     it, or of all but the last of them (the ";" of info lines); line 1 is the status: exactly 3
//     characters, or 1 for a SCIP 1.1 reply (no sum then); its number (strtol) must be one of the
//     expected ones; the reply ends at an empty line; the result is the number of lines − 1.
//   * receive_data: echo, status (exactly 3 chars with a good sum), for Mx a "00" reply is the
//     acceptance and must be followed by an empty line, then "99" scans; timestamp (4 chars,
//     its sum is not checked), data lines each with its sum, an empty line; more steps than
//     last − first + 1 is an error (receive_length_data).
// Used by scip_urg_library_test.cpp to replay urg_library's exact byte sequences.

#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <arpa/inet.h>
#include <cstdint>
#include <cstdlib>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace safenav::hardware::scip::urgl {

inline constexpr int kBufferSize = 64 + 2 + 6;  // urg_sensor.c BUFFER_SIZE
inline constexpr int kMaxTimeoutMs = 140;       // urg_sensor.c MAX_TIMEOUT

inline char checksum(std::string_view s) {
  unsigned char sum = 0;
  for (const char c : s) sum = static_cast<unsigned char>(sum + static_cast<unsigned char>(c));
  return static_cast<char>((sum & 0x3F) + 0x30);
}

inline long decode(std::string_view s) {
  long v = 0;
  for (const char c : s) v = (v << 6) | ((c - 0x30) & 0x3F);
  return v;
}

/// The byte stream to the sensor: a TCP socket or a tty, with urg_library's line reading.
class Link {
 public:
  static std::optional<Link> tcp(int port) {
    const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (fd < 0 || ::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
      if (fd >= 0) ::close(fd);
      return std::nullopt;
    }
    return Link(fd);
  }
  static std::optional<Link> tty(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
    if (fd < 0) return std::nullopt;
    termios t{};
    ::tcgetattr(fd, &t);
    ::cfmakeraw(&t);
    ::tcsetattr(fd, TCSANOW, &t);
    return Link(fd);
  }
  Link(Link&& o) noexcept : fd_(o.fd_), in_(std::move(o.in_)) { o.fd_ = -1; }
  Link(const Link&) = delete;
  Link& operator=(const Link&) = delete;
  Link& operator=(Link&&) = delete;
  ~Link() {
    if (fd_ >= 0) ::close(fd_);
  }

  /// connection_set_baudrate on a serial line (false on TCP or for a rate termios cannot set).
  bool set_baud(int baud) {
    speed_t s = 0;
    switch (baud) {
      case 19200:
        s = B19200;
        break;
      case 57600:
        s = B57600;
        break;
      case 115200:
        s = B115200;
        break;
      case 500000:
        s = B500000;
        break;
      default:
        return false;
    }
    termios t{};
    if (::tcgetattr(fd_, &t) != 0) return false;
    ::cfsetspeed(&t, s);
    return ::tcsetattr(fd_, TCSANOW, &t) == 0;
  }

  bool write(std::string_view bytes) {
    return ::write(fd_, bytes.data(), bytes.size()) == static_cast<ssize_t>(bytes.size());
  }

  /// urg_library's readline: the line without its terminator, −1 if nothing came in time.
  /// `overlong` counts lines that urg_library would have split (> 71 characters).
  int readline(std::string* line, int timeout_ms) {
    line->clear();
    for (;;) {
      while (!in_.empty()) {
        const char c = in_.front();
        in_.erase(0, 1);
        if (c == '\n' || c == '\r') return static_cast<int>(line->size());
        line->push_back(c);
        if (static_cast<int>(line->size()) >= kBufferSize - 1) {
          ++overlong;
          return static_cast<int>(line->size());
        }
      }
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, timeout_ms) <= 0)
        return line->empty() ? -1 : static_cast<int>(line->size());
      char buf[4096];
      const ssize_t n = ::read(fd_, buf, sizeof buf);
      if (n <= 0) return line->empty() ? -1 : static_cast<int>(line->size());
      in_.append(buf, static_cast<std::size_t>(n));
    }
  }

  /// ignore_receive_data / clear_urg_communication_buffer: read lines until a timeout.
  std::vector<std::string> drain(int timeout_ms) {
    std::vector<std::string> lines;
    std::string l;
    while (readline(&l, timeout_ms) >= 0) lines.push_back(l);
    return lines;
  }

  int overlong{0};

 private:
  explicit Link(int fd) : fd_(fd) {}
  int fd_{-1};
  std::string in_;
};

/// scip_response's outcome: `lines` are the lines after the echo (status first), as stored in
/// urg_library's receive_buffer; `error` names the urg_library error it would return.
struct Response {
  int ret{-1};  ///< number of lines − 1 (echo excluded, empty line included), or < 0
  std::vector<std::string> lines;
  std::string error;
};

inline Response scip_response(Link& link, const std::string& command,
                              const std::vector<int>& expected, int timeout_ms) {
  Response r;
  if (!link.write(command)) {
    r.error = "URG_SEND_ERROR";
    return r;
  }
  bool status_ok = false;
  int line_number = 0;
  std::string buf;
  int n = 0;
  do {
    n = link.readline(&buf, timeout_ms);
    if (n < 0) {
      r.error = "URG_NO_RESPONSE after " + std::to_string(line_number) + " lines";
      return r;
    }
    if (line_number == 0) {
      if (buf.compare(0, command.size() - 1, command, 0, command.size() - 1) != 0) {
        r.error = "URG_INVALID_RESPONSE: echo \"" + buf + "\"";
        return r;
      }
    } else {
      r.lines.push_back(buf);
      if (n > 0 && !(line_number == 1 && n == 1)) {
        const char sum = buf[static_cast<std::size_t>(n) - 1];
        const bool ok = sum == checksum(std::string_view(buf).substr(0, n - 1)) ||
                        (n >= 2 && sum == checksum(std::string_view(buf).substr(0, n - 2)));
        if (!ok) {
          r.error = "URG_CHECKSUM_ERROR: \"" + buf + "\"";
          return r;
        }
      }
    }
    if (line_number == 1) {
      if (n == 1) {
        status_ok = true;  // SCIP 1.1 reply
      } else if (n != 3) {
        r.error = "URG_INVALID_RESPONSE: status \"" + buf + "\"";
        return r;
      } else {
        const long status = std::strtol(buf.c_str(), nullptr, 10);
        for (const int e : expected) status_ok = status_ok || e == status;
      }
    }
    ++line_number;
  } while (n > 0);
  if (!status_ok) {
    r.error = "unexpected status \"" + (r.lines.empty() ? "" : r.lines[0]) + "\"";
    return r;
  }
  r.ret = line_number - 1;
  return r;
}

/// urg_sensor.c's copy_token over the reply lines: for each end character in turn, the first
/// line starting with `start` that contains it gives the text between `start` and it. So
/// urg_sensor_firmware_version (ends " (") cuts "FIRM:1.1.3(x y);" at the space, not at the
/// parenthesis. Empty if no line matches (urg_library returns RECEIVE_ERROR_MESSAGE).
inline std::string copy_token(const std::vector<std::string>& lines, std::string_view start,
                              std::string_view ends) {
  for (const char end : ends) {
    for (const std::string& line : lines) {
      if (line.compare(0, start.size(), start) != 0) continue;
      const std::size_t at = line.find(end, start.size());
      if (at != std::string::npos) return line.substr(start.size(), at - start.size());
    }
  }
  return {};
}

/// One receive_data call: the steps of a scan (raw values, intensities interleaved for Mx/Gx
/// with E), its timestamp, or `error`; `stop` for the QT reply.
struct Data {
  std::vector<long> values;
  std::vector<std::vector<long>> echoes;  ///< ND/NE/HD/HE: per step, the distance of each echo
  std::vector<std::vector<long>> echo_intensities;  ///< NE/HE: per step, each echo's intensity
  long timestamp{-1};
  bool stop{false};
  std::string echo;
  std::string error;
};

inline Data receive_data(Link& link, bool single_scan, int timeout_ms) {
  Data d;
  std::string buf;
  if (link.readline(&buf, timeout_ms) <= 0) {
    d.error = "URG_NO_RESPONSE (echo)";
    return d;
  }
  d.echo = buf;
  const bool is_stop = buf == "QT";
  const bool g = buf.size() == 12 && (buf[0] == 'G' || buf[0] == 'H');
  const bool m = buf.size() == 15 && (buf[0] == 'M' || buf[0] == 'N');
  const bool intensity = (g || m) && buf[1] == 'E';
  const bool multi = (g || m) && (buf[0] == 'H' || buf[0] == 'N');
  const int each = (g || m) && buf[1] == 'S' ? 2 : 3;
  const long first = (g || m) ? std::strtol(buf.substr(2, 4).c_str(), nullptr, 10) : 0;
  const long last = (g || m) ? std::strtol(buf.substr(6, 4).c_str(), nullptr, 10) : -1;
  if (link.readline(&buf, timeout_ms) != 3) {
    d.error = "URG_INVALID_RESPONSE: status \"" + buf + "\"";
    return d;
  }
  if (buf[2] != checksum(std::string_view(buf).substr(0, 2))) {
    d.error = "URG_CHECKSUM_ERROR (status)";
    return d;
  }
  if (is_stop) {
    d.stop = link.readline(&buf, timeout_ms) == 0;
    if (!d.stop) d.error = "URG_INVALID_RESPONSE: QT reply not ended by an empty line";
    return d;
  }
  if (!single_scan && buf.compare(0, 2, "00") == 0) {  // the Mx acceptance
    if (link.readline(&buf, timeout_ms) != 0) {
      d.error = "URG_INVALID_RESPONSE: acceptance not ended by an empty line";
      return d;
    }
    return receive_data(link, single_scan, timeout_ms);
  }
  if (buf.compare(0, 2, single_scan ? "00" : "99") != 0) {
    d.error = "URG_INVALID_RESPONSE: status \"" + buf + "\"";
    return d;
  }
  if (link.readline(&buf, timeout_ms) > 0) d.timestamp = decode(std::string_view(buf).substr(0, 4));
  std::string pending;
  int n = 0;
  long steps = 0;
  const std::size_t step_chars = static_cast<std::size_t>(each * (intensity ? 2 : 1));
  do {
    n = link.readline(&buf, timeout_ms);
    if (n > 0) {
      const auto body = std::string_view(buf).substr(0, n - 1);
      if (buf[static_cast<std::size_t>(n) - 1] != checksum(body)) {
        d.error = "URG_CHECKSUM_ERROR (data)";
        return d;
      }
      pending.append(body);
    }
    for (;;) {
      if (multi && !pending.empty() && pending[0] == '&') {  // a further echo of the last step
        if (pending.size() < 1 + step_chars) break;
        if (d.echoes.empty()) {
          d.error = "URG_RECEIVE_ERROR: '&' before the first step";
          return d;
        }
        d.echoes.back().push_back(decode(std::string_view(pending).substr(1, each)));
        if (intensity) {
          d.echo_intensities.back().push_back(
              decode(std::string_view(pending).substr(1 + each, each)));
        }
        pending.erase(0, 1 + step_chars);
        continue;
      }
      if (pending.size() < step_chars) break;
      if (steps > last - first) {
        d.error = "URG_RECEIVE_ERROR: more steps than requested";
        return d;
      }
      const long mm = decode(std::string_view(pending).substr(0, each));
      d.values.push_back(mm);
      if (multi) d.echoes.push_back({mm});
      if (intensity) {
        const long in = decode(std::string_view(pending).substr(each, each));
        d.values.push_back(in);
        if (multi) d.echo_intensities.push_back({in});
      }
      pending.erase(0, step_chars);
      ++steps;
    }
  } while (n > 0);
  if (n < 0) d.error = "URG_NO_RESPONSE (data)";
  return d;
}

}  // namespace safenav::hardware::scip::urgl
