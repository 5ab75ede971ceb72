#include "drivers/transport/pty_transport.h"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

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

int remainingMs(std::chrono::steady_clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<Millis>(deadline - std::chrono::steady_clock::now());
  return left.count() > 0 ? static_cast<int>(left.count()) : 0;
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
  if (fd_ < 0) return makeError(ErrorCode::kClosed, c_.text + ": not open");
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    pollfd p{fd_, POLLIN, 0};
    const int rc = ::poll(&p, 1, remainingMs(deadline));
    if (rc < 0) {
      if (errno == EINTR) continue;
      return makeError(ErrorCode::kIo, c_.text + ": poll: " + std::strerror(errno));
    }
    if (rc == 0)
      return makeError(ErrorCode::kTimeout,
                       c_.text + ": no reply within " + std::to_string(timeout.count()) + " ms");
    if (p.revents & POLLIN) {
      const ssize_t n = ::read(fd_, buffer.data(), buffer.size());
      if (n > 0) return static_cast<std::size_t>(n);
      if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
      if (n == 0 || errno == EIO) {
        return makeError(ErrorCode::kHangUp, c_.text + ": the other end hung up");
      }
      return makeError(ErrorCode::kIo, c_.text + ": read: " + std::strerror(errno));
    }
    if (p.revents & (POLLHUP | POLLERR | POLLNVAL)) {
      return makeError(ErrorCode::kHangUp, c_.text + ": the other end hung up");
    }
  }
}

Result<void> PtyTransport::write(std::span<const std::uint8_t> bytes, Millis timeout) {
  if (fd_ < 0) return makeError(ErrorCode::kClosed, c_.text + ": not open");
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN) {
      return makeError(errno == EIO ? ErrorCode::kHangUp : ErrorCode::kIo,
                       c_.text + ": write: " + std::strerror(errno));
    }
    pollfd p{fd_, POLLOUT, 0};
    const int rc = ::poll(&p, 1, remainingMs(deadline));
    if (rc == 0) return makeError(ErrorCode::kTimeout, c_.text + ": write timed out");
    if (rc > 0 && (p.revents & (POLLHUP | POLLERR))) {
      return makeError(ErrorCode::kHangUp, c_.text + ": the other end hung up");
    }
  }
  return {};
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
  std::uint8_t sink[256];
  while (::read(fd_, sink, sizeof sink) > 0) {
  }
  return {};
}

}  // namespace tvac::drivers
