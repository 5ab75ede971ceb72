#pragma once
/// A campaign's four instruments as drivers (built, not opened) and their status as the operator
/// sees it.

#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bench/roles.h"
#include "campaign/campaign.h"
#include "drivers/instrument.h"

namespace tvac::bench {

struct Instruments {
  std::unique_ptr<drivers::Chamber> chamber;
  std::unique_ptr<drivers::PressureGauge> gauge;
  std::unique_ptr<drivers::Thermometer> reference;
  std::unique_ptr<drivers::PayloadLink> payload;
  /// The instrument of a role (null before it is built).
  drivers::Instrument* at(Role role) const;
};

/// Builds the campaign's drivers (nothing is opened), with each instrument's reply timeout.
/// `override_dir` non-empty points every instrument at <override_dir>/<role> (the simulator's
/// links).
Instruments makeInstruments(const campaign::Campaign& c, const std::string& override_dir = "");

/// One instrument as the operator's window shows it.
struct InstrumentStatus {
  std::string role;  ///< chamber, gauge, reference, payload
  std::string driver, connection;
  std::string state;     ///< the lifecycle state: unconfigured, inactive, active, error
  std::string identity;  ///< as the device identified itself
  std::string reading;   ///< the last reading, with units ("-" before the first)
  std::string error;     ///< the last failure, if any
  drivers::LinkCounters counters;
  /// During a run: seconds since the last fresh, good reading (NaN outside a run), and whether
  /// that is past the instrument's staleness bound.
  double age_s = std::numeric_limits<double>::quiet_NaN();
  bool stale = false;
};

/// What is known of a device between jobs: its state, counters and identity as its last job left
/// them (an instrument is used by its own thread only; this is the copy others read).
struct DeviceSnapshot {
  drivers::LifecycleState state = drivers::LifecycleState::kUnconfigured;
  drivers::LinkCounters counters;
  std::string identity, connection;
  static DeviceSnapshot of(const drivers::Instrument& d);
};

/// The status of one instrument from its snapshot, with its last reading and failure texts.
InstrumentStatus instrumentStatus(const campaign::Campaign& c, Role role, const DeviceSnapshot* d,
                                  const std::string& reading, const std::string& error);

/// The status of each instrument of `in` (roles in order), with the last readings `readings`
/// (role -> text) where known.
std::vector<InstrumentStatus> instrumentStatuses(const campaign::Campaign& c, const Instruments& in,
                                                 const std::map<std::string, std::string>& readings,
                                                 const std::map<std::string, std::string>& errors);

}  // namespace tvac::bench
