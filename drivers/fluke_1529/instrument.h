#pragma once
/// Fluke/Hart 1529 reference thermometer: FORM:STAM ON on connect so that every reading says
/// whether it is new; read() reports stale repeats as not fresh.

#include "drivers/fluke_1529/protocol.h"
#include "drivers/instrument.h"

namespace tvac::drivers {

struct Fluke1529Settings {
  Millis reply_timeout{1000};
};

class Fluke1529 final : public Thermometer {
 public:
  Fluke1529(std::unique_ptr<Transport> transport, Fluke1529Settings settings = {})
      : Thermometer(std::move(transport)), s_(settings) {}

  Result<ThermometerReading> read(int channel) override;

 protected:
  Result<Identity> onConfigure() override;

 private:
  Fluke1529Settings s_;
  LineReader lines_;
};

}  // namespace tvac::drivers
