#pragma once
// Loopback TCP for the tests: a free port, and a listening socket on one.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <utility>

namespace tvac::testing {

/// A socket listening on a free port of 127.0.0.1: {its descriptor, the port}.
inline std::pair<int, int> listenLoopback() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  ::listen(fd, 1);
  socklen_t len = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  return {fd, ntohs(a.sin_port)};
}

/// A port free on 127.0.0.1 now (bound, read back and released), for a server to listen on.
inline int freeLoopbackPort() {
  const auto [fd, port] = listenLoopback();
  ::close(fd);
  return port;
}

}  // namespace tvac::testing
