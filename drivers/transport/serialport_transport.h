#pragma once
/// A real serial port through libserialport (USB adapters, on-board UARTs). libserialport 0.1.1
/// cannot open pseudo-terminals; connection strings route those to PtyTransport.

#include <vector>

#include "drivers/transport/connection.h"

struct sp_port;

namespace tvac::drivers {

class SerialPortTransport final : public Transport {
 public:
  explicit SerialPortTransport(Connection connection) : c_(std::move(connection)) {}
  ~SerialPortTransport() override { close(); }

  Result<void> open() override;
  void close() override;
  bool isOpen() const override { return port_ != nullptr; }
  Result<std::size_t> read(std::span<std::uint8_t> buffer, Millis timeout) override;
  Result<void> write(std::span<const std::uint8_t> bytes, Millis timeout) override;
  Result<void> drain() override;
  Result<void> flush() override;
  const std::string& name() const override { return c_.text; }

 private:
  Connection c_;
  sp_port* port_ = nullptr;
  int fd_ = -1;
};

/// A serial port as libserialport lists it.
struct PortInfo {
  std::string name;
  std::string description;
  std::string transport;  ///< "native", "usb", "bluetooth"
  int usb_vid = -1;       ///< -1 when unknown
  int usb_pid = -1;
  std::string usb_serial;
};

/// Every serial port libserialport finds on this machine; an error if it cannot enumerate.
Result<std::vector<PortInfo>> listSerialPorts();

}  // namespace tvac::drivers
