// Modbus RTU's silent interval (Modbus over serial line V1.02, 2.5.1.1), on a fake clock: the
// F4T driver never starts a request sooner than 3.5 character times after the last byte on the
// line. Regression: the RTU master sent its next request under 1 ms after a reply.

#include "drivers/transport/rtu_silence.h"

#include <gtest/gtest.h>

#include <bit>
#include <deque>
#include <vector>

#include "drivers/transport/connection.h"
#include "drivers/watlow_f4t/instrument.h"

namespace tvac::drivers {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

struct FakeTime {
  Clock::time_point now{};
  SilenceClock clock() {
    return {[this] { return now; }, [this](std::chrono::nanoseconds d) { now += d; }};
  }
};

// CRC-16/MODBUS bit by bit, written here on its own (the driver uses Boost.CRC's table form).
std::uint16_t crc(const std::vector<std::uint8_t>& b) {
  std::uint16_t c = 0xFFFF;
  for (const auto byte : b) {
    c ^= byte;
    for (int k = 0; k < 8; ++k)
      c = (c & 1) ? static_cast<std::uint16_t>((c >> 1) ^ 0xA001) : c >> 1;
  }
  return c;
}

std::vector<std::uint8_t> framed(std::vector<std::uint8_t> body) {
  const auto c = crc(body);
  body.push_back(static_cast<std::uint8_t>(c & 0xFF));
  body.push_back(static_cast<std::uint8_t>(c >> 8));
  return body;
}

/// A Modbus slave at address 1 on a fake line: each request is answered 1 ms (fake) after it
/// is written; a float read at register r holds r itself (low word first), writes are echoed.
/// It records when each request's first byte and each reply's last byte crossed the line.
class FakeSlave final : public Transport {
 public:
  explicit FakeSlave(FakeTime& t) : t_(t) {}
  Result<void> open() override { return {}; }
  void close() override {}
  bool isOpen() const override { return true; }
  Result<std::size_t> read(std::span<std::uint8_t> buffer, Millis timeout) override {
    if (pending_.empty()) {
      t_.now += timeout;
      return makeError(ErrorCode::kTimeout, "fake: nothing");
    }
    std::size_t n = 0;
    while (n < buffer.size() && !pending_.empty()) {
      buffer[n++] = pending_.front();
      pending_.pop_front();
    }
    if (pending_.empty()) reply_end.push_back(t_.now);
    return n;
  }
  Result<void> write(std::span<const std::uint8_t> bytes, Millis) override {
    request_start.push_back(t_.now);
    const std::vector<std::uint8_t> req(bytes.begin(), bytes.end());
    std::vector<std::uint8_t> body;
    if (req[1] == 0x03) {
      body = {1, 3, static_cast<std::uint8_t>(2 * req[5])};
      const auto reg = static_cast<float>((req[2] << 8) | req[3]);
      const auto bits = std::bit_cast<std::uint32_t>(reg);
      for (int i = 0; i < req[5]; ++i) {
        const auto v = static_cast<std::uint16_t>(i % 2 == 0 ? bits & 0xFFFF : bits >> 16);
        body.push_back(static_cast<std::uint8_t>(v >> 8));
        body.push_back(static_cast<std::uint8_t>(v & 0xFF));
      }
    } else {
      body.assign(req.begin(), req.begin() + 6);
    }
    t_.now += 1ms;  // the slave's turnaround
    for (auto b : framed(body)) pending_.push_back(b);
    return {};
  }
  Result<void> drain() override { return {}; }
  Result<void> flush() override { return {}; }
  const std::string& name() const override { return name_; }

  std::vector<Clock::time_point> request_start, reply_end;

 private:
  FakeTime& t_;
  std::deque<std::uint8_t> pending_;
  std::string name_ = "fake";
};

TEST(RtuSilence, IsThreeAndAHalfElevenBitCharactersUpTo19200BaudAndFixedAbove) {
  EXPECT_EQ(rtuSilence(9600).count(), 4010417);  // 38.5 bits / 9600 baud = 4.0104 ms
  EXPECT_EQ(rtuSilence(19200).count(), 2005208);
  EXPECT_EQ(rtuSilence(38400), 1750us);
  EXPECT_EQ(rtuSilence(115200), 1750us);
}

TEST(RtuSilence, AWriteWaitsOutTheIntervalSinceTheLastByteAndNoLonger) {
  FakeTime time;
  auto inner = std::make_unique<FakeSlave>(time);
  auto* slave = inner.get();
  RtuSilenceTransport t(std::move(inner), 9600, time.clock());
  ASSERT_TRUE(t.open().ok());
  const std::uint8_t req[] = {1, 3, 0x0B, 0x04, 0, 2, 0x87, 0xEE};
  ASSERT_TRUE(t.write(req, 100ms).ok());
  std::uint8_t buf[16];
  ASSERT_TRUE(t.read(buf, 100ms).ok());
  const auto reply_end = time.now;
  ASSERT_TRUE(t.write(req, 100ms).ok());
  EXPECT_EQ(slave->request_start.back() - reply_end, rtuSilence(9600));
  // Long after the last byte, nothing to wait for.
  ASSERT_TRUE(t.read(buf, 100ms).ok());
  time.now += 50ms;
  const auto quiet = time.now;
  ASSERT_TRUE(t.write(req, 100ms).ok());
  EXPECT_EQ(slave->request_start.back(), quiet);
}

TEST(RtuSilence, TheF4tDriverLeavesTheIntervalBeforeEveryRequest) {
  FakeTime time;
  auto inner = std::make_unique<FakeSlave>(time);
  auto* slave = inner.get();
  F4tSettings s;
  WatlowF4t chamber(std::make_unique<RtuSilenceTransport>(std::move(inner), 9600, time.clock()), s);
  ASSERT_TRUE(chamber.configure().ok());
  ASSERT_TRUE(chamber.activate().ok());
  for (int i = 0; i < 3; ++i) {
    auto r = chamber.read();
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_FLOAT_EQ(static_cast<float>(r->air_c), 2820.0f);  // the process value register
    ASSERT_TRUE(chamber.setTemperature(-40.0).ok());
  }
  // configure 2, activate 2, then 3 x (4 register reads + 1 write)
  ASSERT_EQ(slave->request_start.size(), 19u);
  ASSERT_EQ(slave->reply_end.size(), slave->request_start.size());
  for (std::size_t k = 1; k < slave->request_start.size(); ++k) {
    EXPECT_GE(slave->request_start[k] - slave->reply_end[k - 1], rtuSilence(9600))
        << "request " << k;
  }
}

TEST(RtuSilence, ConnectionStringsSayWhetherTheyNameALineRate) {
  // The registry keeps the interval on a serial line, and on a pty only if its string names a
  // rate (a pty carries no line timing of its own).
  EXPECT_TRUE(parseConnection("serial:/dev/ttyUSB0?baud=19200").baud_given);
  EXPECT_FALSE(parseConnection("pty:/tmp/x").baud_given);
  EXPECT_TRUE(parseConnection("pty:/tmp/x?baud=9600").baud_given);
}

}  // namespace
}  // namespace tvac::drivers
