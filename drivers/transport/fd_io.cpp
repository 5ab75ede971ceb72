#include "drivers/transport/fd_io.h"

#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace tvac::drivers::fd_io {
namespace {

int remainingMs(std::chrono::steady_clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<Millis>(deadline - std::chrono::steady_clock::now());
  return left.count() > 0 ? static_cast<int>(left.count()) : 0;
}

}  // namespace

Result<std::size_t> read(int fd, std::span<std::uint8_t> buffer, Millis timeout,
                         const std::string& name) {
  if (fd < 0) return makeError(ErrorCode::kClosed, name + ": not open");
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    pollfd p{fd, POLLIN, 0};
    const int rc = ::poll(&p, 1, remainingMs(deadline));
    if (rc < 0) {
      if (errno == EINTR) continue;
      return makeError(ErrorCode::kIo, name + ": poll: " + std::strerror(errno));
    }
    if (rc == 0)
      return makeError(ErrorCode::kTimeout,
                       name + ": no reply within " + std::to_string(timeout.count()) + " ms");
    if (p.revents & POLLIN) {
      const ssize_t n = ::read(fd, buffer.data(), buffer.size());
      if (n > 0) return static_cast<std::size_t>(n);
      if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
      if (n == 0 || errno == EIO || errno == ECONNRESET) {
        return makeError(ErrorCode::kHangUp, name + ": the other end hung up");
      }
      return makeError(ErrorCode::kIo, name + ": read: " + std::strerror(errno));
    }
    if (p.revents & (POLLHUP | POLLERR | POLLNVAL)) {
      return makeError(ErrorCode::kHangUp, name + ": the other end hung up");
    }
  }
}

Result<void> write(int fd, std::span<const std::uint8_t> bytes, Millis timeout,
                   const std::string& name) {
  if (fd < 0) return makeError(ErrorCode::kClosed, name + ": not open");
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN) {
      return makeError(errno == EIO || errno == EPIPE || errno == ECONNRESET ? ErrorCode::kHangUp
                                                                             : ErrorCode::kIo,
                       name + ": write: " + std::strerror(errno));
    }
    pollfd p{fd, POLLOUT, 0};
    const int rc = ::poll(&p, 1, remainingMs(deadline));
    if (rc == 0) return makeError(ErrorCode::kTimeout, name + ": write timed out");
    if (rc > 0 && (p.revents & (POLLHUP | POLLERR))) {
      return makeError(ErrorCode::kHangUp, name + ": the other end hung up");
    }
  }
  return {};
}

void discardInput(int fd) {
  std::uint8_t sink[256];
  while (::read(fd, sink, sizeof sink) > 0) {
  }
}

}  // namespace tvac::drivers::fd_io
