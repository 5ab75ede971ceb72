#include "bench/instruments.h"

#include <filesystem>

#include "drivers/registry.h"

namespace tvac::bench {

drivers::Instrument* Instruments::at(Role role) const {
  switch (role) {
    case Role::kChamber:
      return chamber.get();
    case Role::kGauge:
      return gauge.get();
    case Role::kReference:
      return reference.get();
    case Role::kPayload:
      return payload.get();
  }
  return nullptr;
}

Instruments makeInstruments(const campaign::Campaign& c, const std::string& dir) {
  auto conn = [&](Role role) {
    const auto name = roleText(role);
    const auto& given = c.instruments.at(name).connection;
    // Simulated: the pty in the simulators' folder, or the loopback port they listen on.
    return dir.empty() || given.starts_with("tcp://")
               ? given
               : "pty:" + (std::filesystem::path(dir) / name).string();
  };
  auto options = [&](Role role) {
    drivers::DriverOptions o;
    o.reply_timeout = drivers::Millis(c.instruments.at(roleText(role)).reply_timeout_ms);
    return o;
  };
  auto driver = [&](Role role) { return c.instruments.at(roleText(role)).driver; };
  Instruments in;
  in.chamber =
      drivers::makeChamber(driver(Role::kChamber), conn(Role::kChamber), options(Role::kChamber));
  in.gauge =
      drivers::makePressureGauge(driver(Role::kGauge), conn(Role::kGauge), options(Role::kGauge));
  in.reference = drivers::makeThermometer(driver(Role::kReference), conn(Role::kReference),
                                          options(Role::kReference));
  auto payload = options(Role::kPayload);
  payload.payload_format = c.instruments.at("payload").format;
  in.payload = drivers::makePayloadLink(driver(Role::kPayload), conn(Role::kPayload), payload);
  return in;
}

DeviceSnapshot DeviceSnapshot::of(const drivers::Instrument& d) {
  return {d.state(), d.counters(), d.identity().text(), d.connection()};
}

InstrumentStatus instrumentStatus(const campaign::Campaign& c, Role role, const DeviceSnapshot* d,
                                  const std::string& reading, const std::string& error) {
  InstrumentStatus st;
  st.role = roleText(role);
  if (auto it = c.instruments.find(st.role); it != c.instruments.end())
    st.driver = it->second.driver;
  if (d) {
    st.connection = d->connection;
    st.state = drivers::lifecycleName(d->state);
    st.identity = d->identity;
    st.counters = d->counters;
  } else {
    st.state = "not connected";
  }
  st.reading = reading;
  st.error = error;
  return st;
}

std::vector<InstrumentStatus> instrumentStatuses(const campaign::Campaign& c, const Instruments& in,
                                                 const std::map<std::string, std::string>& readings,
                                                 const std::map<std::string, std::string>& errors) {
  std::vector<InstrumentStatus> out;
  auto text = [](const std::map<std::string, std::string>& m, const std::string& key) {
    const auto it = m.find(key);
    return it == m.end() ? std::string() : it->second;
  };
  for (const Role role : kRoles) {
    const drivers::Instrument* device = in.at(role);
    const auto snapshot = device ? DeviceSnapshot::of(*device) : DeviceSnapshot{};
    out.push_back(instrumentStatus(c, role, device ? &snapshot : nullptr,
                                   text(readings, roleText(role)), text(errors, roleText(role))));
  }
  return out;
}

}  // namespace tvac::bench
