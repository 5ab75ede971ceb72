#pragma once
/// One byte-stream interface for every instrument link: a real serial port through
/// libserialport, or a pseudo-terminal through POSIX termios. Drivers see only this interface
/// and never know which one (or whether a simulator is on the other end).
///
/// Thread contract: a transport is used by one thread at a time.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "drivers/result.h"

namespace tvac::drivers {

using Millis = std::chrono::milliseconds;

/// Serial line settings. On a pseudo-terminal they are accepted and have no effect.
struct SerialSettings {
  int baud = 9600;
  int data_bits = 8;
  char parity = 'N';  ///< 'N', 'E' or 'O'
  int stop_bits = 1;
};

class Transport {
 public:
  virtual ~Transport() = default;

  virtual Result<void> open() = 0;
  virtual void close() = 0;
  virtual bool isOpen() const = 0;

  /// Reads what is available, waiting up to `timeout` for the first byte. Returns at least one
  /// byte, or kTimeout, or kHangUp when the other end has gone.
  virtual Result<std::size_t> read(std::span<std::uint8_t> buffer, Millis timeout) = 0;
  /// Writes every byte within `timeout`.
  virtual Result<void> write(std::span<const std::uint8_t> bytes, Millis timeout) = 0;
  /// Waits until every written byte has left.
  virtual Result<void> drain() = 0;
  /// Discards unread input (stale replies, a gauge's power-up stream).
  virtual Result<void> flush() = 0;

  /// The connection string it was made from, for messages.
  virtual const std::string& name() const = 0;
};

/// Writes a string (convenience for ASCII protocols).
Result<void> writeText(Transport& t, std::string_view text, Millis timeout);

}  // namespace tvac::drivers
