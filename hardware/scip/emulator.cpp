#include "hardware/scip/emulator.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace safenav::hardware::scip {
namespace {

constexpr std::size_t kMaxPendingOutput = 1 << 18;  // [bytes] beyond this a slow client loses data

double steady_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::runtime_error sys_error(const std::string& what) {
  return std::runtime_error(what + ": " + std::strerror(errno));
}

void set_nonblocking(int fd) { ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK); }

}  // namespace

ScipEmulator::ScipEmulator(EmulatedModel model, ScanSource source, EmulatorConfig config)
    : config_(std::move(config)),
      protocol_(std::move(model), std::move(source), config_.timer_offset_ms),
      rng_(1) {
  if (::pipe(wake_) != 0) throw sys_error("ScipEmulator: pipe");
  set_nonblocking(wake_[0]);
  if (config_.transport == EmulatorConfig::Transport::Tcp) {
    listen_fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (listen_fd_ < 0) throw sys_error("ScipEmulator: socket");
    const int one = 1;
    ::setsockopt(listen_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<std::uint16_t>(config_.port));
    if (::inet_pton(AF_INET, config_.host.c_str(), &addr.sin_addr) != 1) {
      throw std::invalid_argument("host = \"" + config_.host +
                                  "\" is invalid: must be an IPv4 address");
    }
    if (::bind(listen_fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
      throw sys_error("ScipEmulator: bind " + config_.host + ":" + std::to_string(config_.port));
    }
    if (::listen(listen_fd_, 4) != 0) throw sys_error("ScipEmulator: listen");
    socklen_t len = sizeof addr;
    ::getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&addr), &len);
    port_ = ntohs(addr.sin_port);
    set_nonblocking(listen_fd_);
  } else {
    open_pty();
  }
  t0_ = steady_now();
}

ScipEmulator::~ScipEmulator() {
  stop();
  close_client();
  if (pty_slave_fd_ >= 0) ::close(pty_slave_fd_);
  if (listen_fd_ >= 0) ::close(listen_fd_);
  for (int fd : wake_) {
    if (fd >= 0) ::close(fd);
  }
  if (!config_.pty_link.empty()) {
    std::error_code ec;
    std::filesystem::remove(config_.pty_link, ec);
  }
}

void ScipEmulator::open_pty() {
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (master < 0) throw sys_error("ScipEmulator: posix_openpt");
  if (::grantpt(master) != 0 || ::unlockpt(master) != 0) {
    ::close(master);
    throw sys_error("ScipEmulator: grantpt/unlockpt");
  }
  char name[128];
  if (::ptsname_r(master, name, sizeof name) != 0) {
    ::close(master);
    throw sys_error("ScipEmulator: ptsname");
  }
  // Hold the slave open in raw mode: no echo of our own output back to us, and no hang-up on
  // the master while no client has the device open.
  const int slave = ::open(name, O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (slave < 0) {
    ::close(master);
    throw sys_error(std::string("ScipEmulator: open ") + name);
  }
  termios tio{};
  ::tcgetattr(slave, &tio);
  ::cfmakeraw(&tio);
  ::tcsetattr(slave, TCSANOW, &tio);
  set_nonblocking(master);
  {
    std::lock_guard lock(mutex_);
    client_fd_ = master;
    pty_slave_fd_ = slave;
    pty_path_ = name;
    ++counters_.connections;
  }
  if (!config_.pty_link.empty()) {
    const std::string tmp = config_.pty_link + ".tmp";
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    std::filesystem::create_symlink(name, tmp, ec);
    if (!ec) std::filesystem::rename(tmp, config_.pty_link, ec);
    if (ec)
      throw std::runtime_error("ScipEmulator: link " + config_.pty_link + ": " + ec.message());
  }
}

void ScipEmulator::close_client() {
  if (client_fd_ >= 0) ::close(client_fd_);
  client_fd_ = -1;
  if (config_.transport == EmulatorConfig::Transport::Pty && pty_slave_fd_ >= 0) {
    ::close(pty_slave_fd_);
    pty_slave_fd_ = -1;
  }
  tx_.clear();
  rx_line_.clear();
}

std::string ScipEmulator::pty_path() const {
  std::lock_guard lock(mutex_);
  return pty_path_;
}

std::string ScipEmulator::endpoint() const {
  if (config_.transport == EmulatorConfig::Transport::Tcp) {
    return "tcp:" + config_.host + ":" + std::to_string(port_);
  }
  return config_.pty_link.empty() ? pty_path() : config_.pty_link;
}

void ScipEmulator::set_faults(const EmulatorFaults& faults) {
  std::lock_guard lock(mutex_);
  if (faults.seed != faults_.seed) rng_.seed(faults.seed);
  faults_ = faults;
}

void ScipEmulator::set_echo_source(EchoSource source) {
  std::lock_guard lock(mutex_);
  protocol_.set_echo_source(std::move(source));
}

void ScipEmulator::disconnect(double absent_for) {
  absent_for_ = absent_for > 0.0 ? absent_for : 0.0;  // NaN and negatives: no absence
  disconnect_requested_ = true;
  const char c = 'd';
  [[maybe_unused]] auto n = ::write(wake_[1], &c, 1);
}

void ScipEmulator::replug() {
  replug_requested_ = true;
  const char c = 'r';
  [[maybe_unused]] auto n = ::write(wake_[1], &c, 1);
}

void ScipEmulator::power_cycle() {
  power_cycle_requested_ = true;
  const char c = 'p';
  [[maybe_unused]] auto n = ::write(wake_[1], &c, 1);
}

EmulatorCounters ScipEmulator::counters() const {
  std::lock_guard lock(mutex_);
  return counters_;
}

std::vector<std::string> ScipEmulator::received_commands() const {
  std::lock_guard lock(mutex_);
  return commands_;
}

double ScipEmulator::now() const { return steady_now() - t0_; }

void ScipEmulator::start() {
  if (thread_.joinable()) return;
  stop_ = false;
  thread_ = std::thread([this] { run(); });
}

void ScipEmulator::stop() {
  if (!thread_.joinable()) return;
  stop_ = true;
  const char c = 's';
  [[maybe_unused]] auto n = ::write(wake_[1], &c, 1);
  thread_.join();
}

namespace {

/// The termios speed as a number [bit/s]; 0 for rates SCIP sensors do not use.
int speed_of(speed_t s) {
  switch (s) {
    case B9600:
      return 9600;
    case B19200:
      return 19200;
    case B38400:
      return 38400;
    case B57600:
      return 57600;
    case B115200:
      return 115200;
    case B230400:
      return 230400;
    case B500000:
      return 500000;
    default:
      return 0;
  }
}

}  // namespace

bool ScipEmulator::line_rate_matches() {
  if (config_.transport != EmulatorConfig::Transport::Pty || pty_slave_fd_ < 0) return true;
  if (!protocol_.model().serial_bit_rates) return true;  // USB-only models ignore the rate
  termios tio{};
  if (::tcgetattr(pty_slave_fd_, &tio) != 0) return true;
  return speed_of(::cfgetospeed(&tio)) == protocol_.bit_rate();
}

void ScipEmulator::handle_input(const char* data, std::size_t n, double t) {
  {
    std::lock_guard lock(mutex_);
    if (!line_rate_matches()) {
      counters_.wrong_rate_bytes += n;
      rx_line_.clear();
      return;
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    const char c = data[i];
    if (c == '\n' || c == '\r') {
      if (c == '\n' && rx_cr_) {  // second half of CR LF
        rx_cr_ = false;
        continue;
      }
      rx_cr_ = c == '\r';
      {
        std::lock_guard lock(mutex_);
        ++counters_.commands;
        commands_.push_back(rx_line_);
        if (commands_.size() > 10000) commands_.erase(commands_.begin());
        protocol_.on_line(rx_line_, t, pending_);
      }
      rx_line_.clear();
    } else {
      rx_cr_ = false;
      if (rx_line_.size() < 1024) rx_line_.push_back(c);
    }
  }
}

void ScipEmulator::send(const std::string& bytes) {
  // Split into lines and apply the configured faults to each one.
  std::lock_guard lock(mutex_);
  if (faults_.stall) return;  // a stalled sensor sends nothing at all
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::size_t begin = 0;
  while (begin < bytes.size()) {
    std::size_t end = bytes.find('\n', begin);
    end = end == std::string::npos ? bytes.size() : end + 1;
    std::string_view line(bytes.data() + begin, end - begin);
    begin = end;
    if (faults_.drop_line_probability > 0 && u(rng_) < faults_.drop_line_probability) {
      ++counters_.dropped_lines;
      continue;
    }
    if (faults_.partial_line_probability > 0 && line.size() > 2 &&
        u(rng_) < faults_.partial_line_probability) {
      ++counters_.partial_lines;
      tx_.append(line.substr(0, line.size() / 2));
      continue;
    }
    if (faults_.corrupt_sum_probability > 0 && line.size() > 2 &&
        u(rng_) < faults_.corrupt_sum_probability) {
      ++counters_.corrupted_lines;
      std::string bad(line);
      char& sum = bad[bad.size() - 2];
      sum = static_cast<char>(sum == '0' ? '1' : sum - 1);
      tx_ += bad;
      continue;
    }
    tx_.append(line);
  }
  if (tx_.size() > kMaxPendingOutput) tx_.clear();  // client not reading: drop like a sensor
}

void ScipEmulator::flush() {
  while (!tx_.empty() && client_fd_ >= 0) {
    // A TCP client that hung up must not kill the emulator's process with SIGPIPE.
    const bool tcp = config_.transport == EmulatorConfig::Transport::Tcp;
    const ssize_t n = tcp ? ::send(client_fd_, tx_.data(), tx_.size(), MSG_NOSIGNAL)
                          : ::write(client_fd_, tx_.data(), tx_.size());
    if (n > 0) {
      tx_.erase(0, static_cast<std::size_t>(n));
      continue;
    }
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) return;
    if (config_.transport == EmulatorConfig::Transport::Tcp) close_client();
    return;
  }
}

void ScipEmulator::run() {
  char buf[4096];
  while (!stop_) {
    if (disconnect_requested_.exchange(false)) {
      {
        std::lock_guard lock(mutex_);
        protocol_.on_line("QT", now(), pending_);  // a dropped link ends the measurement
        pending_.clear();
      }
      close_client();
      if (config_.transport == EmulatorConfig::Transport::Pty) {
        reopen_at_ = now() + absent_for_.load();
        if (absent_for_.load() > 0.0 && !config_.pty_link.empty()) {
          std::error_code ec;  // unplugged: the device node is gone until it comes back
          std::filesystem::remove(config_.pty_link, ec);
        }
      }
    }
    if (replug_requested_.exchange(false) && reopen_at_ >= 0.0) reopen_at_ = now();
    if (reopen_at_ >= 0.0 && now() >= reopen_at_) {
      reopen_at_ = -1.0;
      try {
        open_pty();
      } catch (const std::exception& e) {
        std::fprintf(stderr, "safenav_scip_emulator: %s\n", e.what());
      }
    }
    if (power_cycle_requested_.exchange(false)) {
      std::lock_guard lock(mutex_);
      protocol_.power_cycle(now());
    }
    std::optional<double> due;
    {
      std::lock_guard lock(mutex_);
      const std::size_t before = pending_.size();
      due = protocol_.poll(now(), pending_);
      if (pending_.size() > before) ++counters_.scans;
    }
    if (!pending_.empty()) {
      std::string out;
      out.swap(pending_);
      send(out);
    }
    flush();

    pollfd fds[3];
    nfds_t n = 0;
    fds[n++] = {wake_[0], POLLIN, 0};
    if (listen_fd_ >= 0) fds[n++] = {listen_fd_, POLLIN, 0};
    const int client_index = client_fd_ >= 0 ? static_cast<int>(n) : -1;
    if (client_fd_ >= 0) {
      fds[n++] = {client_fd_, static_cast<short>(POLLIN | (tx_.empty() ? 0 : POLLOUT)), 0};
    }
    int timeout_ms = 100;
    // An unplugged pty waiting for replug() has reopen_at_ = +inf: nothing to wake up for.
    if (reopen_at_ >= 0.0 && std::isfinite(reopen_at_))
      due = due ? std::min(*due, reopen_at_) : reopen_at_;
    if (due)
      timeout_ms = static_cast<int>(std::clamp(std::ceil((*due - now()) * 1000.0), 0.0, 100.0));
    if (::poll(fds, n, timeout_ms) < 0 && errno != EINTR) break;
    if (fds[0].revents & POLLIN) {
      while (::read(wake_[0], buf, sizeof buf) > 0) {
      }
    }
    if (listen_fd_ >= 0 && (fds[1].revents & POLLIN)) {
      const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (fd >= 0) {
        // One client at a time; a new connection replaces a stale one (its peer reconnected).
        close_client();
        std::lock_guard lock(mutex_);
        protocol_.on_line("QT", now(), pending_);
        pending_.clear();
        const int one = 1;
        ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
        client_fd_ = fd;
        ++counters_.connections;
        continue;
      }
    }
    if (client_index >= 0 && client_fd_ >= 0) {
      const short re = fds[client_index].revents;
      if (re & (POLLIN | POLLHUP | POLLERR)) {
        const ssize_t got = ::read(client_fd_, buf, sizeof buf);
        if (got > 0) {
          handle_input(buf, static_cast<std::size_t>(got), now());
        } else if (got == 0 || (errno != EAGAIN && errno != EINTR)) {
          if (config_.transport == EmulatorConfig::Transport::Tcp) {
            std::lock_guard lock(mutex_);
            protocol_.on_line("QT", now(), pending_);
            pending_.clear();
          }
          if (config_.transport == EmulatorConfig::Transport::Tcp) close_client();
        }
      }
    }
  }
}

}  // namespace safenav::hardware::scip
