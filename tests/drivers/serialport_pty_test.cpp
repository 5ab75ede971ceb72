// The libserialport transport, exercised against a pseudo-terminal (PROTOCOLS.md):
//  (a) the port is named "/dev/../../.." + an absolute symlink to the pty, so that
//      libserialport 0.1.1's sysfs check and its open() land on the same file;
//  (b) this executable defines ioctl(): it forwards every request to the kernel and, only when
//      that fails with ENOTTY on a Unix98 pty slave, emulates the modem-line requests that
//      libserialport always makes. GNU ld exports the definition and libserialport binds to it.
// Only this test executable carries the shim; the product's real-port path is unchanged.

#include <gtest/gtest.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <cerrno>
#include <cstdarg>
#include <filesystem>

#include "drivers/transport/connection.h"
#include "drivers/transport/serialport_transport.h"
#include "pty_pair.h"

namespace {
int g_modem_bits = TIOCM_DTR | TIOCM_RTS;

bool isPtySlave(int fd) {
  struct stat st {};
  return fstat(fd, &st) == 0 && S_ISCHR(st.st_mode) && major(st.st_rdev) >= 136 &&
         major(st.st_rdev) <= 143;
}
}  // namespace

extern "C" int ioctl(int fd, unsigned long request, ...) {
  va_list ap;
  va_start(ap, request);
  void* arg = va_arg(ap, void*);
  va_end(ap);
  const long rc = syscall(SYS_ioctl, fd, request, arg);
  if (rc != -1 || errno != ENOTTY || !isPtySlave(fd)) return static_cast<int>(rc);
  int* bits = static_cast<int*>(arg);
  switch (request) {
    case TIOCMGET:
      *bits = g_modem_bits;
      return 0;
    case TIOCMSET:
      g_modem_bits = *bits;
      return 0;
    case TIOCMBIS:
      g_modem_bits |= *bits;
      return 0;
    case TIOCMBIC:
      g_modem_bits &= ~*bits;
      return 0;
    default:
      errno = ENOTTY;
      return -1;
  }
}

namespace tvac::drivers {
namespace {

using namespace std::chrono_literals;

std::string linkTo(const std::string& target, const std::string& name) {
  const auto link = std::filesystem::absolute(std::filesystem::path(::testing::TempDir()) / name);
  std::filesystem::remove(link);
  std::filesystem::create_symlink(target, link);
  return link.string();
}

TEST(SerialPortTransport, TalksToAPtyThroughLibserialport) {
  testing::PtyPair pty;
  const auto port = "/dev/../../.." + linkTo(pty.path(), "sp-pty");
  auto c = parseConnection("serial:" + port + "?baud=9600&format=8N1");
  ASSERT_EQ(c.kind, TransportKind::kSerial);
  auto t = makeTransport(c);
  const auto opened = t->open();
  ASSERT_TRUE(opened.ok()) << opened.error().message;
  ASSERT_TRUE(writeText(*t, "*IDN?\n", 200ms).ok());
  EXPECT_EQ(pty.receive(6), "*IDN?\n");
  pty.send("HART,1529,A1B2,1.20\r\n");
  std::string got;
  std::uint8_t buf[64];
  while (got.size() < 21) {
    auto r = t->read(buf, 500ms);
    ASSERT_TRUE(r.ok()) << r.error().message;
    got.append(reinterpret_cast<char*>(buf), *r);
  }
  EXPECT_EQ(got, "HART,1529,A1B2,1.20\r\n");
  ASSERT_TRUE(t->drain().ok());
  pty.send("stale");
  ASSERT_TRUE(pty.waitUntilDelivered());
  ASSERT_TRUE(t->flush().ok());
  EXPECT_EQ(t->read(buf, 20ms).error().code, ErrorCode::kTimeout);
}

TEST(SerialPortTransport, ReportsAHangUp) {
  testing::PtyPair pty;
  auto t = makeTransport(parseConnection("serial:/dev/../../.." + linkTo(pty.path(), "sp-hup")));
  ASSERT_TRUE(t->open().ok());
  pty.closeMaster();
  std::uint8_t buf[8];
  const auto r = t->read(buf, 500ms);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kHangUp) << r.error().message;
}

TEST(SerialPortTransport, AMissingPortPointsToThePortList) {
  auto t = makeTransport(parseConnection("serial:/dev/ttyUSB97"));
  const auto r = t->open();
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("tvac-bench ports"), std::string::npos) << r.error().message;
}

TEST(SerialPortTransport, ListsPortsWithoutFailing) {
  const auto ports = listSerialPorts();
  ASSERT_TRUE(ports.ok()) << ports.error().message;
  for (const auto& p : *ports) EXPECT_FALSE(p.name.empty());
}

}  // namespace
}  // namespace tvac::drivers
