#include "drivers/transport/pty_transport.h"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "drivers/transport/fd_io.h"

namespace tvac::drivers {
namespace {

speed_t speedFor(int baud) {
  switch (baud) {
    case 1200:
      return B1200;
    case 2400:
      return B2400;
    case 4800:
      return B4800;
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    default:
      return B9600;
  }
}

}  // namespace

Result<void> PtyTransport::open() {
  if (fd_ >= 0) return {};
  const int fd = ::open(c_.path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    return makeError(ErrorCode::kIo,
                     c_.text + ": cannot open " + c_.path + ": " + std::strerror(errno) +
                         (errno == ENOENT ? " (is the device or simulator running?)" : ""));
  }
  termios tio{};
  if (tcgetattr(fd, &tio) != 0) {
    const int e = errno;
    ::close(fd);
    return makeError(ErrorCode::kIo,
                     c_.text + ": " + c_.path + " is not a terminal: " + std::strerror(e));
  }
  cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~static_cast<tcflag_t>(CSIZE | PARENB | PARODD | CSTOPB | CRTSCTS);
  tio.c_cflag |= c_.settings.data_bits == 7 ? CS7 : CS8;
  if (c_.settings.parity != 'N') tio.c_cflag |= PARENB;
  if (c_.settings.parity == 'O') tio.c_cflag |= PARODD;
  if (c_.settings.stop_bits == 2) tio.c_cflag |= CSTOPB;
  cfsetispeed(&tio, speedFor(c_.settings.baud));
  cfsetospeed(&tio, speedFor(c_.settings.baud));
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  if (tcsetattr(fd, TCSANOW, &tio) != 0) {
    const int e = errno;
    ::close(fd);
    return makeError(ErrorCode::kIo, c_.text + ": cannot set raw mode: " + std::strerror(e));
  }
  fd_ = fd;
  return {};
}

void PtyTransport::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

Result<std::size_t> PtyTransport::read(std::span<std::uint8_t> buffer, Millis timeout) {
  return fd_io::read(fd_, buffer, timeout, c_.text);
}

Result<void> PtyTransport::write(std::span<const std::uint8_t> bytes, Millis timeout) {
  return fd_io::write(fd_, bytes, timeout, c_.text);
}

Result<void> PtyTransport::drain() {
  if (fd_ < 0) return makeError(ErrorCode::kClosed, c_.text + ": not open");
  if (tcdrain(fd_) != 0)
    return makeError(ErrorCode::kIo, c_.text + ": drain: " + std::strerror(errno));
  return {};
}

Result<void> PtyTransport::flush() {
  if (fd_ < 0) return makeError(ErrorCode::kClosed, c_.text + ": not open");
  tcflush(fd_, TCIFLUSH);
  // What was already in flight from the other end: read it away without waiting.
  fd_io::discardInput(fd_);
  return {};
}

}  // namespace tvac::drivers
