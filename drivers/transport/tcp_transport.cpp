#include "drivers/transport/tcp_transport.h"

#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "drivers/transport/fd_io.h"

namespace tvac::drivers {
namespace {

/// Connects one address within `timeout`: the socket, or -1 with `why`.
int connectOne(const addrinfo& a, Millis timeout, std::string& why) {
  const int fd = ::socket(a.ai_family, a.ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, a.ai_protocol);
  if (fd < 0) {
    why = std::strerror(errno);
    return -1;
  }
  if (::connect(fd, a.ai_addr, a.ai_addrlen) != 0 && errno != EINPROGRESS) {
    why = std::strerror(errno);
    ::close(fd);
    return -1;
  }
  pollfd p{fd, POLLOUT, 0};
  int rc;
  do {
    rc = ::poll(&p, 1, static_cast<int>(timeout.count()));
  } while (rc < 0 && errno == EINTR);
  int error = 0;
  socklen_t len = sizeof error;
  if (rc == 0) {
    why = "no answer within " + std::to_string(timeout.count()) + " ms";
  } else if (rc < 0 || ::getsockopt(fd, SOL_SOCKET, SO_ERROR, &error, &len) != 0 || error != 0) {
    why = std::strerror(rc < 0 ? errno : error);
  } else {
    const int one = 1;
    ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    return fd;
  }
  ::close(fd);
  return -1;
}

}  // namespace

Result<void> TcpTransport::open() {
  if (fd_ >= 0) return {};
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* list = nullptr;
  const auto port = std::to_string(c_.port);
  if (const int rc = ::getaddrinfo(c_.host.c_str(), port.c_str(), &hints, &list); rc != 0) {
    return makeError(ErrorCode::kIo,
                     c_.text + ": cannot resolve '" + c_.host + "': " + ::gai_strerror(rc));
  }
  std::string why = "no address";
  for (const addrinfo* a = list; a; a = a->ai_next) {
    fd_ = connectOne(*a, c_.connect_timeout, why);
    if (fd_ >= 0) break;
  }
  ::freeaddrinfo(list);
  if (fd_ < 0) {
    return makeError(ErrorCode::kIo, c_.text + ": cannot connect: " + why +
                                         " (is the instrument on the network, and listening on "
                                         "port " +
                                         port + "?)");
  }
  return {};
}

void TcpTransport::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

Result<std::size_t> TcpTransport::read(std::span<std::uint8_t> buffer, Millis timeout) {
  return fd_io::read(fd_, buffer, timeout, c_.text);
}

Result<void> TcpTransport::write(std::span<const std::uint8_t> bytes, Millis timeout) {
  return fd_io::write(fd_, bytes, timeout, c_.text);
}

Result<void> TcpTransport::drain() {
  if (fd_ < 0) return makeError(ErrorCode::kClosed, c_.text + ": not open");
  return {};
}

Result<void> TcpTransport::flush() {
  if (fd_ < 0) return makeError(ErrorCode::kClosed, c_.text + ": not open");
  fd_io::discardInput(fd_);
  return {};
}

}  // namespace tvac::drivers
