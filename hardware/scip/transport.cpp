#include "hardware/scip/transport.hpp"

#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "hardware/serial/termios_config.hpp"

namespace safenav::hardware::scip {
namespace {

int to_ms(double seconds) {
  return static_cast<int>(std::clamp(std::ceil(seconds * 1000.0), 0.0, 3.6e6));
}

long fd_read(int fd, char* buf, std::size_t n, double timeout, std::string* error) {
  if (fd < 0) {
    *error = "not open";
    return -1;
  }
  pollfd p{fd, POLLIN, 0};
  const int r = ::poll(&p, 1, to_ms(timeout));
  if (r < 0) {
    if (errno == EINTR) return 0;
    *error = std::string("poll: ") + std::strerror(errno);
    return -1;
  }
  if (r == 0) return 0;
  const ssize_t got = ::read(fd, buf, n);
  if (got > 0) return got;
  if (got == 0) {
    *error = "connection closed by the sensor";
    return -1;
  }
  if (errno == EAGAIN || errno == EINTR) return 0;
  *error = std::string("read: ") + std::strerror(errno);
  return -1;
}

bool fd_write(int fd, std::string_view bytes, double timeout, std::string* error) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout);
  while (!bytes.empty()) {
    if (fd < 0) {
      *error = "not open";
      return false;
    }
    const ssize_t n = ::send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL);
    if (n > 0) {
      bytes.remove_prefix(static_cast<std::size_t>(n));
      continue;
    }
    if (n < 0 && errno == ENOTSOCK) {  // serial device: plain write
      const ssize_t w = ::write(fd, bytes.data(), bytes.size());
      if (w > 0) {
        bytes.remove_prefix(static_cast<std::size_t>(w));
        continue;
      }
      if (w < 0 && errno != EAGAIN && errno != EINTR) {
        *error = std::string("write: ") + std::strerror(errno);
        return false;
      }
    } else if (n < 0 && errno != EAGAIN && errno != EINTR) {
      *error = std::string("send: ") + std::strerror(errno);
      return false;
    }
    const double left =
        std::chrono::duration<double>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) {
      *error = "write timed out";
      return false;
    }
    pollfd p{fd, POLLOUT, 0};
    ::poll(&p, 1, to_ms(left));
  }
  return true;
}

}  // namespace

TcpTransport::TcpTransport(std::string host, int port, double connect_timeout)
    : host_(std::move(host)), port_(port), connect_timeout_(connect_timeout) {
  if (port_ <= 0 || port_ > 65535) {
    throw std::invalid_argument("port = " + std::to_string(port_) +
                                " is invalid: must be in [1, 65535]");
  }
  if (!std::isfinite(connect_timeout_) || connect_timeout_ <= 0) {
    throw std::invalid_argument("connect_timeout = " + std::to_string(connect_timeout_) +
                                " s is invalid: must be > 0");
  }
}

TcpTransport::~TcpTransport() { close(); }

std::string TcpTransport::describe() const { return "tcp:" + host_ + ":" + std::to_string(port_); }

bool TcpTransport::open(std::string* error) {
  close();
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* res = nullptr;
  const std::string port = std::to_string(port_);
  if (const int rc = ::getaddrinfo(host_.c_str(), port.c_str(), &hints, &res); rc != 0) {
    *error = "cannot resolve " + host_ + ": " + ::gai_strerror(rc);
    return false;
  }
  fd_ = ::socket(res->ai_family, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) {
    ::freeaddrinfo(res);
    *error = std::string("socket: ") + std::strerror(errno);
    return false;
  }
  const int rc = ::connect(fd_, res->ai_addr, res->ai_addrlen);
  ::freeaddrinfo(res);
  if (rc != 0 && errno != EINPROGRESS) {
    *error = "connect to " + describe() + ": " + std::strerror(errno);
    close();
    return false;
  }
  if (rc != 0) {
    pollfd p{fd_, POLLOUT, 0};
    if (::poll(&p, 1, to_ms(connect_timeout_)) <= 0) {
      *error = "connect to " + describe() + ": no answer within " +
               std::to_string(connect_timeout_) + " s";
      close();
      return false;
    }
    int so_error = 0;
    socklen_t len = sizeof so_error;
    ::getsockopt(fd_, SOL_SOCKET, SO_ERROR, &so_error, &len);
    if (so_error != 0) {
      *error = "connect to " + describe() + ": " + std::strerror(so_error);
      close();
      return false;
    }
  }
  const int one = 1;
  ::setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  return true;
}

void TcpTransport::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

long TcpTransport::read(char* buf, std::size_t n, double timeout, std::string* error) {
  return fd_read(fd_, buf, n, timeout, error);
}

bool TcpTransport::write(std::string_view bytes, double timeout, std::string* error) {
  return fd_write(fd_, bytes, timeout, error);
}

SerialTransport::SerialTransport(std::string path, int baud)
    : path_(std::move(path)), baud_(baud), current_baud_(baud) {
  serial::require_supported_baud(baud_);  // a configuration error: throw now, not per reconnect
}

SerialTransport::~SerialTransport() { close(); }

bool SerialTransport::open(std::string* error) {
  current_baud_ = baud_;
  if (!port_.open(path_, baud_)) {
    *error = port_.last_error();
    return false;
  }
  return true;
}

bool SerialTransport::set_baud(int baud, std::string* error) {
  if (!port_.is_open()) {
    *error = path_ + " is not open";
    return false;
  }
  try {
    serial::configure_raw(port_.fd(), baud);
  } catch (const std::exception& e) {
    *error = path_ + ": " + e.what();
    return false;
  }
  current_baud_ = baud;
  return true;
}

void SerialTransport::close() { port_.close(); }

long SerialTransport::read(char* buf, std::size_t n, double timeout, std::string* error) {
  const serial::IoResult r = port_.read_some({reinterpret_cast<std::uint8_t*>(buf), n},
                                             std::chrono::milliseconds(to_ms(timeout)));
  switch (r.status) {
    case serial::IoStatus::Ok:
      return static_cast<long>(r.bytes);
    case serial::IoStatus::Timeout:
      return 0;
    case serial::IoStatus::Closed:
      *error = path_ + " hung up or vanished";
      return -1;
    case serial::IoStatus::Error:
      break;
  }
  *error = path_ + ": read failed" + (port_.last_error().empty() ? "" : ": " + port_.last_error());
  return -1;
}

bool SerialTransport::write(std::string_view bytes, double timeout, std::string* error) {
  const serial::IoResult r =
      port_.write_all({reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()},
                      std::chrono::milliseconds(to_ms(timeout)));
  if (r.status == serial::IoStatus::Ok && r.bytes == bytes.size()) return true;
  *error = path_ + ": write " + serial::to_string(r.status);
  return false;
}

std::unique_ptr<ByteTransport> make_transport(const std::string& endpoint) {
  if (!endpoint.empty() && endpoint[0] == '/') return std::make_unique<SerialTransport>(endpoint);
  std::string rest = endpoint.rfind("tcp:", 0) == 0 ? endpoint.substr(4) : endpoint;
  const std::size_t colon = rest.rfind(':');
  if (colon == std::string::npos || colon == 0) {
    throw std::invalid_argument("endpoint = \"" + endpoint +
                                "\" is invalid: must be tcp:HOST:PORT or a device path");
  }
  int port = 0;
  try {
    port = std::stoi(rest.substr(colon + 1));
  } catch (const std::exception&) {
    throw std::invalid_argument("endpoint = \"" + endpoint + "\" is invalid: port not numeric");
  }
  return std::make_unique<TcpTransport>(rest.substr(0, colon), port);
}

}  // namespace safenav::hardware::scip
