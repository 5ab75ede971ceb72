#pragma once
/// Pfeiffer TPG 261/262 gauge controller: ACK/NAK then ENQ; the power-up stream is flushed on
/// connect; gauge status codes are surfaced; readings are converted from the controller's unit.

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

  /// Sends a mnemonic, expects ACK, sends ENQ and returns the data line. A NAK is a kDevice
  /// error carrying the controller's ERR word.
  /// `stale_lines` lines that are not a handshake may come first (the tail of the power-up
  /// stream) and are skipped.
  Result<std::string> request(std::string_view mnemonic, int stale_lines = 0);

 protected:
  Result<Identity> onConfigure() override;

 private:
  TpgSettings s_;
  LineReader lines_;
  tpg::Unit unit_ = tpg::Unit::kMbar;
};

}  // namespace tvac::drivers
