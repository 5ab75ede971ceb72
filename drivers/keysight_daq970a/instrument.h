#pragma once
/// A Keysight DAQ970A (or 34970A / 34972A) thermocouple scanner as the reference thermometer:
/// on LAN (`tcp://host:5025`, SCPI's raw socket) or on a 34970A's RS-232 (57600 8N1 by the
/// guide; unverified). The campaign's `channel` (101 ... 340) is the reference air's
/// thermocouple; it is configured (type T, internal reference junction, 1 PLC, °C) and made the
/// scan list on its first read, the instrument's error queue checked after. Each read is one
/// scan (READ?): a new measurement, always fresh. An open thermocouple (overload) is a device
/// error naming the channel. A scan that times out configures the channel again on the next
/// read (a restarted instrument has lost it; a slow reply looks the same, and configuring again
/// is harmless).

#include "drivers/driver_info.h"
#include "drivers/instrument.h"

namespace tvac::drivers {

struct Daq970aSettings {
  Millis reply_timeout{2000};  ///< a scan of one channel at 1 PLC takes well under a second
  char thermocouple = 'T';     ///< J, K, T, E, N, R, S or B
};

class Daq970a final : public Thermometer {
 public:
  Daq970a(std::unique_ptr<Transport> transport, Daq970aSettings settings = {})
      : Thermometer(std::move(transport)), s_(settings) {}

  Result<ThermometerReading> read(int channel) override;

 protected:
  Result<Identity> onConfigure() override;

 private:
  Result<void> configureChannel(int channel);
  Result<ThermometerReading> readOnce(int channel);
  Daq970aSettings s_;
  LineReader lines_;
  int configured_ = 0;  ///< the channel the scan list holds (0: none yet)
};

/// This instrument's row of the registry (drivers/driver_info.h).
DriverInfo daq970aDriver();

}  // namespace tvac::drivers
