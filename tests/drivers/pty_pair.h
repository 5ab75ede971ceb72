#pragma once
// A real pseudo-terminal for driver tests: the test plays the device on the master side; the
// code under test opens the slave by path, as it would a serial port.

#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <string>

namespace tvac::testing {

class PtyPair {
 public:
  PtyPair() {
    int slave = -1;
    if (openpty(&master_, &slave, nullptr, nullptr, nullptr) != 0)
      throw std::runtime_error("openpty");
    termios tio{};
    tcgetattr(slave, &tio);
    cfmakeraw(&tio);
    tcsetattr(slave, TCSANOW, &tio);
    path_ = ttyname(slave);
    slave_keep_ = slave;  // keeps the master readable while no client is connected
  }
  ~PtyPair() {
    closeMaster();
    if (slave_keep_ >= 0) ::close(slave_keep_);
  }
  PtyPair(const PtyPair&) = delete;
  PtyPair& operator=(const PtyPair&) = delete;

  const std::string& path() const { return path_; }
  int master() const { return master_; }

  void send(const std::string& bytes) const {
    if (::write(master_, bytes.data(), bytes.size()) != static_cast<ssize_t>(bytes.size())) {
      throw std::runtime_error("pty write");
    }
  }

  /// Reads until `n` bytes or the timeout.
  std::string receive(std::size_t n, int timeout_ms = 1000) const {
    std::string out;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (out.size() < n) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                            deadline - std::chrono::steady_clock::now())
                            .count();
      if (left <= 0) break;
      pollfd p{master_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left)) <= 0) break;
      char buf[256];
      const ssize_t k = ::read(master_, buf, std::min(sizeof buf, n - out.size()));
      if (k <= 0) break;
      out.append(buf, static_cast<std::size_t>(k));
    }
    return out;
  }

  /// Waits (event-driven, up to 1 s) until sent bytes sit in the slave's input queue.
  bool waitUntilDelivered() const {
    pollfd p{slave_keep_, POLLIN, 0};
    return ::poll(&p, 1, 1000) == 1;
  }

  /// The device goes away: the slave side then sees a hang-up.
  void closeMaster() {
    if (master_ >= 0) ::close(master_);
    master_ = -1;
    if (slave_keep_ >= 0) ::close(slave_keep_);
    slave_keep_ = -1;
  }

 private:
  int master_ = -1;
  int slave_keep_ = -1;
  std::string path_;
};

}  // namespace tvac::testing
