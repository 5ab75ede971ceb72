#include "bench/instrument_session.h"

#include <cmath>
#include <cstdio>

#include "common/number_text.h"

namespace tvac::bench {

InstrumentSession::InstrumentSession(const campaign::Campaign& c,
                                     const StartSimulators& start_simulators, double speed)
    : campaign_(c) {
  // The instruments' live readings: the simulators in real time (nobody steps a lockstep clock).
  if (start_simulators) sim_ = start_simulators(campaign_, SimulatorTiming{false, speed}, 1);
  in_ = makeInstruments(campaign_, sim_.dir);
}

InstrumentSession::~InstrumentSession() { disconnect(); }

std::vector<InstrumentStatus> InstrumentSession::connect() {
  auto configure = [this](const char* role, drivers::Instrument* device) {
    if (!device || device->state() == drivers::LifecycleState::kInactive ||
        device->state() == drivers::LifecycleState::kActive) {
      return;
    }
    auto r = device->state() == drivers::LifecycleState::kError ? device->reconnect()
                                                                : device->configure();
    if (r) {
      errors_.erase(role);
    } else {
      errors_[role] = r.error().message;
    }
  };
  configure("chamber", in_.chamber.get());
  configure("gauge", in_.gauge.get());
  configure("reference", in_.reference.get());
  configure("payload", in_.payload.get());
  return poll();
}

std::vector<InstrumentStatus> InstrumentSession::poll() {
  auto usable = [](const drivers::Instrument* d) {
    return d && d->state() != drivers::LifecycleState::kUnconfigured &&
           d->state() != drivers::LifecycleState::kError;
  };
  auto note = [this](const char* role, const auto& r) {
    if (!r) errors_[role] = r.error().message;
    return static_cast<bool>(r);
  };
  if (usable(in_.chamber.get())) {
    if (auto r = in_.chamber->read(); note("chamber", r)) {
      readings_["chamber"] =
          "air " + fixedText(r->air_c, 2) + " °C (set " + fixedText(r->air_setpoint_c, 2) + " °C)";
    }
  }
  if (usable(in_.gauge.get())) {
    if (auto r = in_.gauge->read(); note("gauge", r)) {
      readings_["gauge"] = fixedText(r->pressure_kpa, 2) + " kPa (" + r->status_text + ")";
    }
  }
  if (usable(in_.reference.get())) {
    const int channel = campaign_.instruments.at("reference").channel;
    if (auto r = in_.reference->read(channel); note("reference", r)) {
      readings_["reference"] = fixedText(r->temperature_c, 3) + " °C, channel " +
                               std::to_string(r->channel) + (r->fresh ? "" : " (repeat)");
    }
  }
  if (usable(in_.payload.get())) {
    if (auto r = in_.payload->read(drivers::Millis(200)); note("payload", r) && !r->empty()) {
      const auto& f = r->back();
      readings_["payload"] = "frame " + std::to_string(f.sequence) + ": T0-T3 " +
                             fixedText(f.node_c[0], 2) + " / " + fixedText(f.node_c[1], 2) + " / " +
                             fixedText(f.node_c[2], 2) + " / " + fixedText(f.node_c[3], 2) +
                             " °C, heater " + fixedText(f.heater_w, 2) + " W";
    }
  }
  return statuses();
}

std::vector<InstrumentStatus> InstrumentSession::disconnect() {
  for (drivers::Instrument* d : std::initializer_list<drivers::Instrument*>{
           in_.chamber.get(), in_.gauge.get(), in_.reference.get(), in_.payload.get()}) {
    if (d && d->state() == drivers::LifecycleState::kActive) (void)d->deactivate();
  }
  auto st = statuses();
  // Closing is destroying: fresh, unconfigured drivers take their place.
  in_ = makeInstruments(campaign_, sim_.dir);
  readings_.clear();
  for (auto& s : st) s.state = "disconnected";
  return st;
}

std::vector<InstrumentStatus> InstrumentSession::statuses() const {
  return instrumentStatuses(campaign_, in_, readings_, errors_);
}

}  // namespace tvac::bench
