#pragma once
/// A tty through POSIX termios and poll(): raw mode, non-blocking. Used for pseudo-terminals,
/// which libserialport 0.1.1 refuses (PROTOCOLS.md), and works on any tty.

#include "drivers/transport/connection.h"

namespace tvac::drivers {

class PtyTransport final : public Transport {
 public:
  explicit PtyTransport(Connection connection) : c_(std::move(connection)) {}
  ~PtyTransport() override { close(); }

  Result<void> open() override;
  void close() override;
  bool isOpen() const override { return fd_ >= 0; }
  Result<std::size_t> read(std::span<std::uint8_t> buffer, Millis timeout) override;
  Result<void> write(std::span<const std::uint8_t> bytes, Millis timeout) override;
  Result<void> drain() override;
  Result<void> flush() override;
  const std::string& name() const override { return c_.text; }

 private:
  Connection c_;
  int fd_ = -1;
};

}  // namespace tvac::drivers
