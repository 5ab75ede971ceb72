#pragma once
/// A TCP connection to an instrument on the LAN (`tcp://host:port`): the F4T's Modbus TCP
/// (port 502), a SCPI instrument's raw socket (5025), a serial-to-Ethernet converter. Connects
/// within Connection::connect_timeout, Nagle off (a request is one small write); the other end
/// closing is a hang-up, as on a serial line, and open() connects again.

#include "drivers/transport/connection.h"

namespace tvac::drivers {

class TcpTransport final : public Transport {
 public:
  explicit TcpTransport(Connection connection) : c_(std::move(connection)) {}
  ~TcpTransport() override { close(); }

  Result<void> open() override;
  void close() override;
  bool isOpen() const override { return fd_ >= 0; }
  Result<std::size_t> read(std::span<std::uint8_t> buffer, Millis timeout) override;
  Result<void> write(std::span<const std::uint8_t> bytes, Millis timeout) override;
  /// A socket has no line to drain: every written byte is with the kernel already.
  Result<void> drain() override;
  Result<void> flush() override;
  const std::string& name() const override { return c_.text; }

 private:
  Connection c_;
  int fd_ = -1;
};

}  // namespace tvac::drivers
