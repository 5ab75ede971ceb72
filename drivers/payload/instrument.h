#pragma once
/// The payload's telemetry link: frames stream in at the payload's rate; read() drains what
/// has arrived through the resyncing parser.

#include "drivers/driver_info.h"
#include "drivers/instrument.h"

namespace tvac::drivers {

struct PayloadSettings {
  /// configure() waits this long (real time) for a first good frame; 0 (the default) does not
  /// wait: the bench checks for frames on its own clock, which may be simulated.
  Millis first_frame_timeout{0};
};

class PayloadTelemetry final : public PayloadLink {
 public:
  /// `format`: the payload's declared telemetry format; none: the bench's own $TVP.
  PayloadTelemetry(std::unique_ptr<Transport> transport, PayloadSettings settings = {},
                   std::shared_ptr<const payload_format::Format> format = nullptr)
      : PayloadLink(std::move(transport)),
        s_(settings),
        parser_(format ? payload::Parser(std::move(format)) : payload::Parser()) {}

  Result<std::vector<payload::Frame>> read(Millis timeout) override;
  const payload::ParserStats& stats() const override { return parser_.stats(); }
  Result<void> command(const payload::Command& command) override;

 protected:
  Result<Identity> onConfigure() override;

 private:
  PayloadSettings s_;
  payload::Parser parser_;
  std::vector<payload::Frame> pending_;
  std::uint32_t command_sequence_ = 0;
};

/// This instrument's row of the registry (drivers/driver_info.h).
DriverInfo payloadDriver();

}  // namespace tvac::drivers
