#pragma once
/// Watlow F4T chamber controller over Modbus RTU: loop 1 air temperature (°C), loop 2 pressure
/// (kPa). Lifecycle and transactions; the framing is in protocol.h.

#include "drivers/driver_info.h"
#include "drivers/instrument.h"
#include "drivers/watlow_f4t/protocol.h"

namespace tvac::drivers {

struct F4tSettings {
  std::uint8_t address = 1;
  int temperature_loop = 1;
  int pressure_loop = 2;  ///< 0: no pressure loop
  Millis reply_timeout{500};
  int retries = 1;  ///< further tries after a timeout or a corrupt reply
  /// Modbus TCP (on a tcp:// connection) instead of RTU: MBAP framing, transaction ids.
  bool modbus_tcp = false;
};

class WatlowF4t final : public Chamber {
 public:
  WatlowF4t(std::unique_ptr<Transport> transport, F4tSettings settings = {})
      : Chamber(std::move(transport)), s_(settings) {}

  bool controlsPressure() const override { return s_.pressure_loop > 0; }
  Result<ChamberReading> read() override;
  Result<void> setTemperature(double setpoint_c) override;
  Result<void> setPressure(double setpoint_kpa) override;
  /// kStart writes the profile (16558) and step (16560) to run, then the start action (16562).
  Result<void> profile(ProfileAction action, int number = 1, int step = 1) override;
  /// Terminates a running profile, sets every loop to automatic, writes the safe set points, then
  /// reads back the set points, loop modes and profile state.
  Result<SafeStateReadback> enterSafeState(double temperature_c, double pressure_kpa) override;

  /// The controller's own set-point ramp on a loop (1 or 2): the working set point moves toward
  /// the set point at `rate_per_minute` (°C or kPa per minute); nullopt turns ramping off.
  Result<void> setRamp(int loop, std::optional<double> rate_per_minute);

  Result<float> readFloat(std::uint16_t reg);
  Result<std::uint16_t> readRegister(std::uint16_t reg);
  Result<void> writeFloat(std::uint16_t reg, float value);
  Result<void> writeRegister(std::uint16_t reg, std::uint16_t value);

 protected:
  Result<Identity> onConfigure() override;
  Result<void> onActivate() override;

 private:
  Result<ChamberReading> readOnce();
  Result<f4t::Reply> transact(const std::vector<std::uint8_t>& request, std::uint8_t function,
                              std::uint16_t reg);
  Result<f4t::Reply> transactOnce(const std::vector<std::uint8_t>& request, std::uint8_t function,
                                  std::uint16_t reg);
  /// A whole reply (RTU form) as the request's result: a bad frame, the F4T's refusal, or it.
  Result<f4t::Reply> parsed(const std::vector<std::uint8_t>& reply, std::uint8_t function,
                            std::uint16_t reg);
  Error noAnswer(std::uint16_t reg) const;
  /// One request over Modbus TCP: `rtu` sent as its PDU behind an MBAP header.
  Result<std::vector<std::uint8_t>> exchangeTcp(const std::vector<std::uint8_t>& rtu,
                                                std::uint16_t reg);
  F4tSettings s_;
  std::uint8_t late_function_ = f4t::kReadHolding;  ///< of the request that last timed out
  std::uint16_t transaction_ = 0;                   ///< Modbus TCP: the last request's id
};

/// This instrument's row of the registry (drivers/driver_info.h).
DriverInfo watlowF4tDriver();

}  // namespace tvac::drivers
