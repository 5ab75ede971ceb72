#pragma once
/// Fluke/Hart 1529 reference thermometer: FORM:STAM ON and UNIT:TEMP C on connect, so that every
/// reading says whether it is new; read() reports stale repeats as not fresh.
///
/// On a live line (PROTOCOLS.md): every request discards what is waiting first (after a timeout
/// the late reply too: a query in error gets no reply at all, so timeouts are ordinary here);
/// a reading must be stamped, of the channel asked for, and not older than the last one taken
/// from that channel. A bare number means the readout restarted (it powers up with FORM:STAM
/// OFF): the driver sends its settings again and asks once more.

#include "drivers/driver_info.h"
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
  Result<ThermometerReading> readOnce(int channel);
  Result<void> sendSettings();
  Fluke1529Settings s_;
  LineReader lines_;
  long last_stamp_[fluke1529::kChannels] = {-1, -1, -1, -1};  ///< per channel, seconds
};

/// This instrument's row of the registry (drivers/driver_info.h).
DriverInfo fluke1529Driver();

}  // namespace tvac::drivers
