#include "drivers/transport/serialport_transport.h"

#include <libserialport.h>
#include <poll.h>

namespace tvac::drivers {
namespace {

// libserialport's last error, freed as its manual asks.
std::string lastError() {
  char* msg = sp_last_error_message();
  std::string s = msg ? msg : "unknown error";
  sp_free_error_message(msg);
  return s;
}

Error spError(const Connection& c, const char* what, sp_return rc) {
  std::string detail;
  switch (rc) {
    case SP_ERR_ARG:
      detail = "bad argument or no such port";
      break;
    case SP_ERR_FAIL:
      detail = lastError();
      break;
    case SP_ERR_MEM:
      detail = "out of memory";
      break;
    case SP_ERR_SUPP:
      detail = "not supported on this port";
      break;
    default:
      detail = "error " + std::to_string(rc);
  }
  return makeError(ErrorCode::kIo, c.text + ": " + what + ": " + detail);
}

int remainingMs(std::chrono::steady_clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<Millis>(deadline - std::chrono::steady_clock::now());
  return left.count() > 0 ? static_cast<int>(left.count()) : 0;
}

}  // namespace

Result<void> SerialPortTransport::open() {
  if (port_) return {};
  sp_port* port = nullptr;
  if (auto rc = sp_get_port_by_name(c_.path.c_str(), &port); rc != SP_OK) {
    return makeError(ErrorCode::kIo, c_.text + ": no serial port " + c_.path +
                                         " (is it plugged in? 'tvac-bench ports' lists them)");
  }
  if (auto rc = sp_open(port, SP_MODE_READ_WRITE); rc != SP_OK) {
    auto e = spError(c_, "cannot open", rc);
    sp_free_port(port);
    return e;
  }
  const auto& s = c_.settings;
  const sp_parity parity = s.parity == 'E'   ? SP_PARITY_EVEN
                           : s.parity == 'O' ? SP_PARITY_ODD
                                             : SP_PARITY_NONE;
  sp_return rc = sp_set_baudrate(port, s.baud);
  if (rc == SP_OK) rc = sp_set_bits(port, s.data_bits);
  if (rc == SP_OK) rc = sp_set_parity(port, parity);
  if (rc == SP_OK) rc = sp_set_stopbits(port, s.stop_bits);
  if (rc == SP_OK) rc = sp_set_flowcontrol(port, SP_FLOWCONTROL_NONE);
  if (rc != SP_OK) {
    auto e = spError(c_, "cannot configure the line", rc);
    sp_close(port);
    sp_free_port(port);
    return e;
  }
  if (sp_get_port_handle(port, &fd_) != SP_OK) fd_ = -1;
  port_ = port;
  return {};
}

void SerialPortTransport::close() {
  if (!port_) return;
  sp_close(port_);
  sp_free_port(port_);
  port_ = nullptr;
  fd_ = -1;
}

Result<std::size_t> SerialPortTransport::read(std::span<std::uint8_t> buffer, Millis timeout) {
  if (!port_) return makeError(ErrorCode::kClosed, c_.text + ": not open");
  // poll() on the port's descriptor sees a hang-up that sp_wait() reports as "ready" and reads
  // then return 0 forever (PROTOCOLS.md).
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    pollfd p{fd_, POLLIN, 0};
    const int rc = ::poll(&p, 1, remainingMs(deadline));
    if (rc < 0 && errno == EINTR) continue;
    if (rc < 0) return makeError(ErrorCode::kIo, c_.text + ": poll failed");
    if (rc == 0) {
      return makeError(ErrorCode::kTimeout,
                       c_.text + ": no reply within " + std::to_string(timeout.count()) + " ms");
    }
    if (p.revents & POLLIN) {
      const int n = sp_nonblocking_read(port_, buffer.data(), buffer.size());
      if (n > 0) return static_cast<std::size_t>(n);
      if (n < 0) return spError(c_, "read", static_cast<sp_return>(n));
      return makeError(ErrorCode::kHangUp, c_.text + ": the port hung up");
    }
    if (p.revents & (POLLHUP | POLLERR | POLLNVAL)) {
      return makeError(ErrorCode::kHangUp, c_.text + ": the port hung up");
    }
  }
}

Result<void> SerialPortTransport::write(std::span<const std::uint8_t> bytes, Millis timeout) {
  if (!port_) return makeError(ErrorCode::kClosed, c_.text + ": not open");
  const int n =
      sp_blocking_write(port_, bytes.data(), bytes.size(), static_cast<unsigned>(timeout.count()));
  if (n < 0) return spError(c_, "write", static_cast<sp_return>(n));
  if (static_cast<std::size_t>(n) < bytes.size()) {
    return makeError(ErrorCode::kTimeout, c_.text + ": write timed out");
  }
  return {};
}

Result<void> SerialPortTransport::drain() {
  if (!port_) return makeError(ErrorCode::kClosed, c_.text + ": not open");
  if (auto rc = sp_drain(port_); rc != SP_OK) return spError(c_, "drain", rc);
  return {};
}

Result<void> SerialPortTransport::flush() {
  if (!port_) return makeError(ErrorCode::kClosed, c_.text + ": not open");
  if (auto rc = sp_flush(port_, SP_BUF_INPUT); rc != SP_OK) return spError(c_, "flush", rc);
  return {};
}

Result<std::vector<PortInfo>> listSerialPorts() {
  sp_port** ports = nullptr;
  if (auto rc = sp_list_ports(&ports); rc != SP_OK) {
    return makeError(ErrorCode::kIo, std::string("cannot list serial ports: ") +
                                         (rc == SP_ERR_FAIL ? lastError() : "error"));
  }
  std::vector<PortInfo> out;
  for (int i = 0; ports[i]; ++i) {
    PortInfo info;
    const char* name = sp_get_port_name(ports[i]);
    const char* desc = sp_get_port_description(ports[i]);
    info.name = name ? name : "";
    info.description = desc ? desc : "";
    switch (sp_get_port_transport(ports[i])) {
      case SP_TRANSPORT_USB: {
        info.transport = "usb";
        int vid = -1, pid = -1;
        if (sp_get_port_usb_vid_pid(ports[i], &vid, &pid) == SP_OK) {
          info.usb_vid = vid;
          info.usb_pid = pid;
        }
        const char* serial = sp_get_port_usb_serial(ports[i]);
        info.usb_serial = serial ? serial : "";
        break;
      }
      case SP_TRANSPORT_BLUETOOTH:
        info.transport = "bluetooth";
        break;
      default:
        info.transport = "native";
    }
    out.push_back(std::move(info));
  }
  sp_free_port_list(ports);
  return out;
}

}  // namespace tvac::drivers
