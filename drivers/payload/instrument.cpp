#include "drivers/payload/instrument.h"

#include <stdexcept>

#include "payload_formats/format.h"

namespace tvac::drivers {

Result<Identity> PayloadTelemetry::onConfigure() {
  // Frames that queued up while nobody listened are stale: start from what arrives now.
  if (auto f = transport().flush(); !f) return f.error();
  parser_.resetLine();
  pending_.clear();
  const auto deadline = std::chrono::steady_clock::now() + s_.first_frame_timeout;
  while (s_.first_frame_timeout.count() > 0 && pending_.empty()) {
    const auto left =
        std::chrono::duration_cast<Millis>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      return makeError(ErrorCode::kTimeout, connection() + ": no telemetry frame within " +
                                                std::to_string(s_.first_frame_timeout.count()) +
                                                " ms (is the payload powered and on this port?)");
    }
    auto r = read(left);
    if (!r) return r.error();
    pending_ = std::move(*r);
  }
  return Identity{"tvac", "payload telemetry", "", "frames " + parser_.format().name};
}

Result<std::vector<payload::Frame>> PayloadTelemetry::read(Millis timeout) {
  std::vector<payload::Frame> out = std::move(pending_);
  pending_.clear();
  auto sink = [&](const payload::Frame& f) { out.push_back(f); };
  std::uint8_t buf[4096];
  Millis wait = out.empty() ? timeout : Millis(0);
  while (true) {
    auto r = transport().read(buf, wait);
    if (!r) {
      if (r.error().code == ErrorCode::kTimeout) return out;  // quiet link: not an error here
      noteError(r.error());
      return r.error();
    }
    parser_.feed(std::span(buf, *r), sink);
    wait = Millis(0);  // drain what is already there, then return
  }
}

Result<void> PayloadTelemetry::command(const payload::Command& c) {
  if (!parser_.format().tvc_commands) {
    return makeError(ErrorCode::kDevice,
                     connection() + ": the payload's format '" + parser_.format().name +
                         "' takes no commands (its file says commands = \"none\"); a profile "
                         "segment that commands the heater or the test load needs a payload "
                         "that takes $TVC commands");
  }
  std::string line;
  try {
    line = payload::encodeCommand(command_sequence_++, c);
  } catch (const std::invalid_argument& e) {
    return makeError(ErrorCode::kDevice, connection() + ": " + e.what());
  }
  return send(line, Millis(1000));
}

DriverInfo payloadDriver() {
  Capabilities caps;
  caps.nodes = payload::kNodes;
  caps.heater_node = 0;
  caps.test_load_node = 1;  // the mainboard (docs/protocols.md, "Commands")
  return {"tvac-payload",
          Role::kPayload,
          "the payload's telemetry frames ($TVP, or its declared format)",
          {115200, 8, 'N', 1},
          caps,
          [](const Connection& c, const DriverOptions& o) -> std::unique_ptr<Instrument> {
            return std::make_unique<PayloadTelemetry>(makeTransport(c), PayloadSettings{},
                                                      o.payload_format);
          }};
}

}  // namespace tvac::drivers
