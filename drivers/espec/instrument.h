#pragma once
/// Espec P-300 / SCP-220 chamber controller, ASCII. The dialect has no pressure loop: pressure
/// comes from the gauge, and setPressure() says so.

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
  Result<void> profile(ProfileAction action) override;

 protected:
  Result<Identity> onConfigure() override;
  Result<void> onActivate() override;
  Result<void> onDeactivate() override;

 private:
  Result<void> setting(const std::string& text);
  EspecSettings s_;
  LineReader lines_;
};

}  // namespace tvac::drivers
