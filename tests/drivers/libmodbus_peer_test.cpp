// The F4T driver against a Modbus RTU server built on libmodbus (an independent implementation
// of the framing), over two pseudo-terminals joined by a relay, as a null-modem cable would.

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <modbus.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cstring>
#include <thread>

#include "common/loopback.h"
#include "drivers/registry.h"
#include "drivers/transport/connection.h"
#include "drivers/watlow_f4t/instrument.h"
#include "drivers/watlow_f4t/protocol.h"
#include "pty_pair.h"

namespace tvac::drivers {
namespace {

void putFloat(modbus_mapping_t* m, int reg, float v) {
  const auto r = f4t::floatToRegisters(v);
  m->tab_registers[reg - m->start_registers] = r[0];
  m->tab_registers[reg - m->start_registers + 1] = r[1];
}

float getFloat(modbus_mapping_t* m, int reg) {
  return f4t::registersToFloat(m->tab_registers[reg - m->start_registers],
                               m->tab_registers[reg - m->start_registers + 1]);
}

/// The F4T's registers as a libmodbus mapping: 2700 .. 2999 cover both loops' entries the
/// driver uses; the set-point ranges, the air at 21.5 °C (set point 20), the pressure at 99 kPa.
modbus_mapping_t* f4tRegisters() {
  modbus_mapping_t* map = modbus_mapping_new_start_address(0, 0, 0, 0, 2700, 300, 0, 0);
  if (!map) return nullptr;
  putFloat(map, f4t::kRangeLow, -70.0f);
  putFloat(map, f4t::kRangeHigh, 180.0f);
  putFloat(map, f4t::kProcessValue, 21.5f);
  putFloat(map, f4t::kWorkingSetPoint, 20.0f);
  putFloat(map, f4t::loopRegister(f4t::kProcessValue, 2), 99.0f);
  putFloat(map, f4t::loopRegister(f4t::kWorkingSetPoint, 2), 100.0f);
  return map;
}

TEST(LibmodbusPeer, F4tDriverTalksToALibmodbusServer) {
  testing::PtyPair server_side, driver_side;
  std::atomic<bool> stop{false};
  // Relay bytes between the two masters: the server's port and the driver's port.
  std::thread relay([&] {
    char buf[256];
    while (!stop) {
      pollfd p[2] = {{server_side.master(), POLLIN, 0}, {driver_side.master(), POLLIN, 0}};
      if (::poll(p, 2, 10) <= 0) continue;
      for (int i = 0; i < 2; ++i) {
        if (!(p[i].revents & POLLIN)) continue;
        const ssize_t n = ::read(p[i].fd, buf, sizeof buf);
        if (n > 0) {
          const int to = i == 0 ? driver_side.master() : server_side.master();
          if (::write(to, buf, static_cast<std::size_t>(n)) != n) return;
        }
      }
    }
  });

  modbus_mapping_t* map = f4tRegisters();
  ASSERT_NE(map, nullptr);

  modbus_t* ctx = modbus_new_rtu(server_side.path().c_str(), 9600, 'N', 8, 1);
  ASSERT_NE(ctx, nullptr);
  modbus_set_slave(ctx, 1);
  ASSERT_EQ(modbus_connect(ctx), 0) << modbus_strerror(errno);
  modbus_set_indication_timeout(ctx, 0, 50000);
  std::thread server([&] {
    std::uint8_t query[MODBUS_RTU_MAX_ADU_LENGTH];
    while (!stop) {
      const int n = modbus_receive(ctx, query);
      if (n > 0) modbus_reply(ctx, query, n, map);
    }
  });

  auto chamber = makeChamber("watlow-f4t", "pty:" + driver_side.path());
  const auto id = chamber->configure();
  EXPECT_TRUE(id.ok()) << id.error().message;
  const auto r = chamber->read();
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_FLOAT_EQ(static_cast<float>(r->air_c), 21.5f);
  EXPECT_FLOAT_EQ(static_cast<float>(r->pressure_kpa), 99.0f);
  ASSERT_TRUE(chamber->setTemperature(-40.0).ok());
  ASSERT_TRUE(chamber->activate().ok());
  stop = true;
  server.join();
  relay.join();
  EXPECT_FLOAT_EQ(getFloat(map, f4t::kSetPoint), -40.0f);
  EXPECT_EQ(map->tab_registers[f4t::kLoopMode - map->start_registers], f4t::kAuto);
  modbus_close(ctx);
  modbus_free(ctx);
  modbus_mapping_free(map);
}

// The F4T on the LAN: the driver over tcp:// against libmodbus's Modbus TCP server (MBAP framing
// and transaction ids by an independent implementation).
TEST(LibmodbusPeer, F4tDriverTalksModbusTcpToALibmodbusServer) {
  modbus_mapping_t* map = f4tRegisters();
  ASSERT_NE(map, nullptr);
  const int port = testing::freeLoopbackPort();
  modbus_t* ctx = modbus_new_tcp("127.0.0.1", port);
  ASSERT_NE(ctx, nullptr);
  const int listener = modbus_tcp_listen(ctx, 1);
  ASSERT_GE(listener, 0) << modbus_strerror(errno);
  std::atomic<bool> stop{false};
  std::thread server([&] {
    int s = listener;
    if (modbus_tcp_accept(ctx, &s) < 0) return;
    modbus_set_indication_timeout(ctx, 0, 50000);
    std::uint8_t query[MODBUS_TCP_MAX_ADU_LENGTH];
    while (!stop) {
      const int n = modbus_receive(ctx, query);
      if (n > 0) modbus_reply(ctx, query, n, map);
      if (n < 0 && errno != ETIMEDOUT) break;  // the driver closed the connection
    }
  });
  {
    auto chamber = makeChamber("watlow-f4t", "tcp://127.0.0.1:" + std::to_string(port));
    const auto id = chamber->configure();
    EXPECT_TRUE(id.ok()) << id.error().message;
    const auto r = chamber->read();
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_FLOAT_EQ(static_cast<float>(r->air_c), 21.5f);
    EXPECT_FLOAT_EQ(static_cast<float>(r->pressure_kpa), 99.0f);
    ASSERT_TRUE(chamber->setTemperature(-40.0).ok());
    ASSERT_TRUE(chamber->activate().ok());
    EXPECT_EQ(chamber->counters().foreign_lines + chamber->counters().late_replies, 0u);
  }
  stop = true;
  server.join();
  EXPECT_FLOAT_EQ(getFloat(map, f4t::kSetPoint), -40.0f);
  EXPECT_EQ(map->tab_registers[f4t::kLoopMode - map->start_registers], f4t::kAuto);
  ::close(listener);
  modbus_close(ctx);
  modbus_free(ctx);
  modbus_mapping_free(map);
}

// A reply that comes after the driver gave up on its request carries that request's
// transaction id: the driver drops it and takes the reply to its retry, never the late one for
// it. A scripted server holds the first request's reply (111) until the retry has come, then
// sends both, the late one first: whatever the machine's speed, the retry sees the late reply.
TEST(LibmodbusPeer, AModbusTcpReplyThatComesLateIsNeverTakenForTheNextOne) {
  const auto [listener, port] = testing::listenLoopback();
  std::thread server([&] {
    const int c = ::accept(listener, nullptr, nullptr);
    std::uint8_t req[2][12];
    for (auto& r : req) {
      std::size_t have = 0;
      while (have < 12) {  // a read-holding request: 7 + 5 bytes
        const ssize_t n = ::read(c, r + have, 12 - have);
        if (n <= 0) return;
        have += static_cast<std::size_t>(n);
      }
    }
    for (int k = 0; k < 2; ++k) {
      const auto regs = f4t::floatToRegisters(k == 0 ? 111.0f : 21.5f);
      const std::uint8_t reply[] = {req[k][0],
                                    req[k][1],
                                    0,
                                    0,
                                    0,
                                    7,
                                    req[k][6],
                                    3,
                                    4,
                                    static_cast<std::uint8_t>(regs[0] >> 8),
                                    static_cast<std::uint8_t>(regs[0] & 0xFF),
                                    static_cast<std::uint8_t>(regs[1] >> 8),
                                    static_cast<std::uint8_t>(regs[1] & 0xFF)};
      if (::write(c, reply, sizeof reply) != static_cast<ssize_t>(sizeof reply)) break;
    }
    char rest;
    (void)::read(c, &rest, 1);  // until the driver closes
    ::close(c);
  });
  F4tSettings s;
  s.modbus_tcp = true;
  s.reply_timeout = Millis(300);
  Result<float> v = makeError(ErrorCode::kClosed, "not run");
  std::uint64_t foreign = 0;
  {
    auto link = makeTransport(parseConnection("tcp://127.0.0.1:" + std::to_string(port)));
    if (link->open().ok()) {
      WatlowF4t chamber(std::move(link), s);
      v = chamber.readFloat(f4t::kProcessValue);  // times out once, then the retry
      foreign = chamber.counters().late_replies;
    }
  }
  server.join();
  ::close(listener);
  ASSERT_TRUE(v.ok()) << v.error().message;
  EXPECT_FLOAT_EQ(*v, 21.5f);
  EXPECT_EQ(foreign, 1u);  // the late 111, dropped by its transaction id (a late reply)
}

}  // namespace
}  // namespace tvac::drivers
