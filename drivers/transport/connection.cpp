#include "drivers/transport/connection.h"

#include <sys/stat.h>
#include <sys/sysmacros.h>

#include <algorithm>
#include <charconv>
#include <stdexcept>

#include "drivers/transport/pty_transport.h"
#include "drivers/transport/serialport_transport.h"
#include "drivers/transport/tcp_transport.h"

namespace tvac::drivers {
namespace {

[[noreturn]] void fail(const std::string& text, const std::string& why) {
  throw std::invalid_argument("connection '" + text + "': " + why);
}

int parseInt(const std::string& text, const std::string& key, const std::string& value) {
  int v = 0;
  auto r = std::from_chars(value.data(), value.data() + value.size(), v);
  if (r.ec != std::errc() || r.ptr != value.data() + value.size()) {
    fail(text, key + "=" + value + " is not a whole number");
  }
  return v;
}

}  // namespace

bool isPseudoTerminal(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0 || !S_ISCHR(st.st_mode)) return false;
  const auto m = major(st.st_rdev);
  return m >= 136 && m <= 143;  // Unix98 pty slaves
}

std::optional<std::string> connectionProblem(const std::string& text) {
  try {
    (void)parseConnection(text);
  } catch (const std::invalid_argument& e) {
    return std::string(e.what());
  }
  return std::nullopt;
}

namespace {

/// tcp://HOST:PORT[?connect_timeout_ms=N]
Connection parseTcp(const std::string& text, Connection c) {
  c.kind = TransportKind::kTcp;
  std::string rest = text.substr(6);
  std::string query;
  if (const auto q = rest.find('?'); q != std::string::npos) {
    query = rest.substr(q + 1);
    rest = rest.substr(0, q);
  }
  std::size_t port_at = std::string::npos;
  if (rest.starts_with("[")) {
    const auto close = rest.find(']');
    if (close == std::string::npos) fail(text, "an IPv6 address is written [addr]:port");
    c.host = rest.substr(1, close - 1);
    if (close + 1 < rest.size() && rest[close + 1] == ':') port_at = close + 2;
  } else {
    const auto colon = rest.rfind(':');
    c.host = rest.substr(0, colon);
    if (colon != std::string::npos) port_at = colon + 1;
  }
  if (c.host.empty()) fail(text, "no host; write tcp://HOST:PORT, e.g. tcp://192.168.1.20:502");
  if (port_at == std::string::npos || port_at >= rest.size())
    fail(text, "no port; write tcp://HOST:PORT (Modbus TCP 502, SCPI raw socket 5025)");
  c.port = parseInt(text, "port", rest.substr(port_at));
  if (c.port < 1 || c.port > 65535)
    fail(text, "port " + std::to_string(c.port) + " is not in 1 ... 65535");
  if (!query.empty()) {
    const auto eq = query.find('=');
    const auto key = query.substr(0, eq);
    if (key != "connect_timeout_ms" || eq == std::string::npos)
      fail(text, "unknown parameter '" + query +
                     "'; tcp:// knows connect_timeout_ms (baud and "
                     "format are a serial line's)");
    const int ms = parseInt(text, key, query.substr(eq + 1));
    if (ms < 10 || ms > 60000) fail(text, "connect_timeout_ms must be in [10, 60000]");
    c.connect_timeout = Millis(ms);
  }
  c.path = c.host + ":" + std::to_string(c.port);
  return c;
}

}  // namespace

Connection parseConnection(const std::string& text, const SerialSettings& defaults) {
  Connection c;
  c.text = text;
  c.settings = defaults;
  if (text.starts_with("tcp://")) return parseTcp(text, c);
  std::string rest = text;
  bool explicit_kind = false;
  if (const auto colon = rest.find(':'); colon != std::string::npos && rest[0] != '/') {
    const auto scheme = rest.substr(0, colon);
    if (scheme == "serial") {
      c.kind = TransportKind::kSerial;
    } else if (scheme == "pty") {
      c.kind = TransportKind::kPty;
    } else {
      fail(text, "unknown scheme '" + scheme + "'; use serial:PATH, pty:PATH or tcp://HOST:PORT");
    }
    explicit_kind = true;
    rest = rest.substr(colon + 1);
  }
  std::string query;
  if (const auto q = rest.find('?'); q != std::string::npos) {
    query = rest.substr(q + 1);
    rest = rest.substr(0, q);
  }
  if (rest.empty()) fail(text, "no device path");
  c.path = rest;
  std::size_t start = 0;
  while (!query.empty() && start <= query.size()) {
    const auto amp = query.find('&', start);
    const auto item =
        query.substr(start, amp == std::string::npos ? std::string::npos : amp - start);
    const auto eq = item.find('=');
    if (eq == std::string::npos) fail(text, "parameter '" + item + "' needs a value (key=value)");
    const auto key = item.substr(0, eq), value = item.substr(eq + 1);
    if (key == "baud") {
      c.settings.baud = parseInt(text, key, value);
      c.baud_given = true;
      static constexpr int kRates[] = {1200, 2400, 4800, 9600, 19200, 38400, 57600, 115200};
      if (std::find(std::begin(kRates), std::end(kRates), c.settings.baud) == std::end(kRates)) {
        fail(text, "baud=" + value + " is not a standard rate (1200 ... 115200)");
      }
    } else if (key == "format") {
      if (value.size() != 3 || (value[0] != '7' && value[0] != '8') ||
          (value[1] != 'N' && value[1] != 'E' && value[1] != 'O') ||
          (value[2] != '1' && value[2] != '2')) {
        fail(text,
             "format=" + value + " is not of the form 8N1 (bits 7|8, parity N|E|O, stop 1|2)");
      }
      c.settings.data_bits = value[0] - '0';
      c.settings.parity = value[1];
      c.settings.stop_bits = value[2] - '0';
    } else {
      fail(text, "unknown parameter '" + key + "'; known: baud, format");
    }
    if (amp == std::string::npos) break;
    start = amp + 1;
  }
  if (!explicit_kind) {
    // A bare path: a pty if it is one now; otherwise libserialport, which only opens /dev/ names.
    c.kind = isPseudoTerminal(c.path) || !c.path.starts_with("/dev/") ? TransportKind::kPty
                                                                      : TransportKind::kSerial;
  }
  return c;
}

std::unique_ptr<Transport> makeTransport(const Connection& c) {
  if (c.kind == TransportKind::kPty) return std::make_unique<PtyTransport>(c);
  if (c.kind == TransportKind::kTcp) return std::make_unique<TcpTransport>(c);
  return std::make_unique<SerialPortTransport>(c);
}

Result<void> writeText(Transport& t, std::string_view text, Millis timeout) {
  return t.write(std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()),
                 timeout);
}

const char* errorCodeName(ErrorCode code) {
  switch (code) {
    case ErrorCode::kTimeout:
      return "timeout";
    case ErrorCode::kIo:
      return "I/O error";
    case ErrorCode::kHangUp:
      return "hang-up";
    case ErrorCode::kBadFrame:
      return "bad frame";
    case ErrorCode::kDevice:
      return "device error";
    case ErrorCode::kClosed:
      return "not open";
  }
  return "?";
}

}  // namespace tvac::drivers
