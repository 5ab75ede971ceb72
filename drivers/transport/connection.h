#pragma once
/// Connection strings choose the transport (DESIGN.md, STYLE.md habit 2):
///
///   serial:/dev/ttyUSB0?baud=9600&format=8N1   a real port, through libserialport
///   pty:/tmp/tvac-sim/chamber                   a pseudo-terminal, through POSIX termios
///   /dev/ttyUSB0  or  /tmp/tvac-sim/chamber     a bare path: a pty if it is one, else serial
///   tcp://192.168.1.20:502                      an instrument on the LAN (TcpTransport):
///                                               host name, IPv4 or [IPv6] address, and port;
///                                               ?connect_timeout_ms=N (default 3000)
///
/// Parameters: baud (e.g. 9600, 19200), format (data bits, parity N/E/O, stop bits: 8N1, 7E1).
/// An unknown scheme or parameter, or a bad value, throws std::invalid_argument with the whole
/// string in the message, at configuration time, before anything is opened.

#include <memory>
#include <optional>
#include <string>

#include "drivers/transport/transport.h"

namespace tvac::drivers {

enum class TransportKind { kSerial, kPty, kTcp };

struct Connection {
  TransportKind kind = TransportKind::kSerial;
  std::string path;
  SerialSettings settings;
  bool baud_given = false;  ///< the string named a baud rate (else settings.baud is the default)
  std::string text;         ///< the string as given
  std::string host;         ///< tcp: the host (an IPv6 address without its brackets)
  int port = 0;             ///< tcp
  Millis connect_timeout{3000};  ///< tcp
};

/// Parses a connection string; `defaults` supplies what the string leaves out (the driver's
/// factory settings). Throws std::invalid_argument.
Connection parseConnection(const std::string& text, const SerialSettings& defaults = {});
/// Why `text` is no connection string (what parseConnection would throw); none when it is.
std::optional<std::string> connectionProblem(const std::string& text);

/// True if the path (after symlinks) is a Unix98 pseudo-terminal slave.
bool isPseudoTerminal(const std::string& path);

/// Makes the transport a connection string names; it is not opened yet.
std::unique_ptr<Transport> makeTransport(const Connection& connection);

}  // namespace tvac::drivers
