#pragma once
/// Espec P-300 / SCP-220 chamber controller, ASCII. The dialect has no pressure loop: pressure
/// comes from the gauge, and setPressure() says so.
///
/// On a live line (PROTOCOLS.md): every request discards what is waiting first (after a
/// timeout, the late reply too); a query takes only a reply of its own shape (or NA:); a setting
/// takes only the OK: echo of the command it sent (a stale echo cannot confirm it); NA:<reason>
/// is a device error with the controller's reason. Configure steps are retried once. While
/// active, every read also asks MON?: a controller that restarted comes up in STANDBY, and the
/// driver puts it back in CONSTANT.

#include "drivers/driver_info.h"
#include "drivers/espec/protocol.h"
#include "drivers/instrument.h"

namespace tvac::drivers {

struct EspecSettings {
  int address = 0;  ///< RS-485 address, 0 for RS-232
  Millis reply_timeout{3000};
};

class EspecChamber final : public Chamber {
 public:
  EspecChamber(std::unique_ptr<Transport> transport, EspecSettings settings = {})
      : Chamber(std::move(transport)), s_(settings) {}

  bool controlsPressure() const override { return false; }
  Result<ChamberReading> read() override;
  Result<void> setTemperature(double setpoint_c) override;
  Result<void> setPressure(double setpoint_kpa) override;
  Result<void> profile(ProfileAction action, int number, int step) override;
  /// MODE, CONSTANT (ends a running program), the safe set point, then TEMP? and MODE? read back.
  Result<SafeStateReadback> enterSafeState(double temperature_c, double pressure_kpa) override;

 protected:
  Result<Identity> onConfigure() override;
  Result<void> onActivate() override;
  Result<void> onDeactivate() override;

 private:
  Result<ChamberReading> readOnce();
  Result<void> setting(const std::string& text);
  /// A query whose reply `parse` must accept; NA: is a device error.
  template <typename T, typename Parse>
  Result<T> ask(const std::string& text, Parse parse);
  EspecSettings s_;
  LineReader lines_;
};

/// This instrument's row of the registry (drivers/driver_info.h).
DriverInfo especDriver();

}  // namespace tvac::drivers
