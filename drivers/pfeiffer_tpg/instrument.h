#pragma once
/// Pfeiffer TPG 261/262 gauge controller: ACK/NAK then ENQ; gauge status codes are surfaced;
/// readings are converted from the controller's unit.
///
/// On a live line (PROTOCOLS.md): a controller that powers up streams readings every second until
/// it hears a character. Every request discards what is waiting first (after a timeout, the late
/// reply too), sends its mnemonic (which ends any stream), skips lines that are not a handshake,
/// and takes after ENQ only data of the shape its mnemonic gives. A stream it did not ask for
/// means the controller restarted: the driver then reads the unit again before it trusts a value.

#include "drivers/driver_info.h"
#include "drivers/instrument.h"
#include "drivers/pfeiffer_tpg/protocol.h"

namespace tvac::drivers {

struct TpgSettings {
  int gauge = 1;  ///< PR1 or PR2
  Millis reply_timeout{1000};
};

class PfeifferTpg final : public PressureGauge {
 public:
  PfeifferTpg(std::unique_ptr<Transport> transport, TpgSettings settings = {})
      : PressureGauge(std::move(transport)), s_(settings) {}

  Result<GaugeReading> read() override;
  tpg::Unit unit() const { return unit_; }

  /// Sends a mnemonic, expects ACK (lines that are not a handshake, such as the tail of a
  /// reading stream, are skipped), sends ENQ and returns the data line, which `shape` must
  /// accept. A NAK is a kDevice error carrying the controller's ERR word.
  Result<std::string> request(std::string_view mnemonic, const ReplyShape& shape);

 protected:
  Result<Identity> onConfigure() override;

 private:
  Result<GaugeReading> readOnce();
  Result<void> readUnit();
  TpgSettings s_;
  LineReader lines_;
  tpg::Unit unit_ = tpg::Unit::kMbar;
  bool stream_seen_ = false;  ///< a reading arrived that nobody asked for
};

/// This instrument's row of the registry (drivers/driver_info.h).
DriverInfo tpgDriver();

}  // namespace tvac::drivers
