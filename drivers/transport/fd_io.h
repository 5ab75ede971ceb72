#pragma once
/// Reads and writes on a non-blocking file descriptor with poll(): what a pseudo-terminal and a
/// TCP socket share (PtyTransport, TcpTransport). `name` is the connection string, for messages.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "drivers/transport/transport.h"

namespace tvac::drivers::fd_io {

/// At least one byte within `timeout`, or kTimeout; kHangUp when the other end has gone.
Result<std::size_t> read(int fd, std::span<std::uint8_t> buffer, Millis timeout,
                         const std::string& name);
/// Every byte within `timeout`.
Result<void> write(int fd, std::span<const std::uint8_t> bytes, Millis timeout,
                   const std::string& name);
/// Reads away what has arrived, without waiting.
void discardInput(int fd);

}  // namespace tvac::drivers::fd_io
