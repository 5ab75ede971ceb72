// The F4T driver against a Modbus RTU server built on libmodbus (an independent implementation
// of the framing), over two pseudo-terminals joined by a relay, as a null-modem cable would.

#include <gtest/gtest.h>
#include <modbus.h>
#include <poll.h>
#include <unistd.h>

#include <atomic>
#include <cstring>
#include <thread>

#include "drivers/registry.h"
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

  // Registers 2730 .. 2989 cover both loops' map entries used by the driver.
  modbus_mapping_t* map = modbus_mapping_new_start_address(0, 0, 0, 0, 2700, 300, 0, 0);
  ASSERT_NE(map, nullptr);
  putFloat(map, f4t::kRangeLow, -70.0f);
  putFloat(map, f4t::kRangeHigh, 180.0f);
  putFloat(map, f4t::kProcessValue, 21.5f);
  putFloat(map, f4t::kWorkingSetPoint, 20.0f);
  putFloat(map, f4t::loopRegister(f4t::kProcessValue, 2), 99.0f);
  putFloat(map, f4t::loopRegister(f4t::kWorkingSetPoint, 2), 100.0f);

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

}  // namespace
}  // namespace tvac::drivers
