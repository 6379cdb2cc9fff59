#pragma once
// Byte transports for the SCIP driver: TCP (Ethernet models, sensor is the server on 10940)
// and serial/USB-ACM (URG-04LX, UTM-30LX USB; also any pty path). Opening and I/O failures are
// run-time outcomes (returned with a reason), never exceptions.

#include <memory>
#include <string>
#include <string_view>

#include "hardware/serial/serial_port.hpp"

namespace safenav::hardware::scip {

class ByteTransport {
 public:
  virtual ~ByteTransport() = default;
  /// Opens the link; false with a reason on failure.
  virtual bool open(std::string* error) = 0;
  virtual void close() = 0;
  /// Reads up to n bytes waiting at most timeout [s]: > 0 bytes read, 0 timeout, -1 closed or
  /// failed (reason in *error).
  virtual long read(char* buf, std::size_t n, double timeout, std::string* error) = 0;
  /// Writes everything within timeout [s]; false with a reason.
  virtual bool write(std::string_view bytes, double timeout, std::string* error) = 0;
  /// "tcp:192.168.0.10:10940" or "/dev/ttyACM0".
  virtual std::string describe() const = 0;
  /// The line's bit rate [bit/s] now; 0 where the notion does not apply (TCP).
  virtual int baud() const { return 0; }
  /// Changes the host side's bit rate (serial lines only); false with a reason otherwise.
  virtual bool set_baud(int /*baud*/, std::string* error) {
    *error = describe() + " has no bit rate";
    return false;
  }
};

/// Non-blocking connect with a timeout; TCP_NODELAY.
class TcpTransport final : public ByteTransport {
 public:
  TcpTransport(std::string host, int port, double connect_timeout = 2.0);
  ~TcpTransport() override;
  bool open(std::string* error) override;
  void close() override;
  long read(char* buf, std::size_t n, double timeout, std::string* error) override;
  bool write(std::string_view bytes, double timeout, std::string* error) override;
  std::string describe() const override;

 private:
  std::string host_;
  int port_;
  double connect_timeout_;
  int fd_{-1};
};

/// Raw 8N1 termios device via serial::SerialPort (the bit rate has no effect on USB CDC-ACM,
/// SPEC p.16). Throws std::invalid_argument for a baud rate termios does not know.
class SerialTransport final : public ByteTransport {
 public:
  explicit SerialTransport(std::string path, int baud = 115200);
  ~SerialTransport() override;
  bool open(std::string* error) override;
  void close() override;
  long read(char* buf, std::size_t n, double timeout, std::string* error) override;
  bool write(std::string_view bytes, double timeout, std::string* error) override;
  std::string describe() const override { return path_; }
  int baud() const override { return current_baud_; }
  bool set_baud(int baud, std::string* error) override;

 private:
  std::string path_;
  int baud_;          // configured: every open() starts here
  int current_baud_;  // after set_baud()
  serial::SerialPort port_;
};

/// "tcp:HOST:PORT", "HOST:PORT" (TCP), or a device path starting with '/' (serial).
/// Throws std::invalid_argument for anything else.
std::unique_ptr<ByteTransport> make_transport(const std::string& endpoint);

}  // namespace safenav::hardware::scip
