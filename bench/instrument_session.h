#pragma once
/// A campaign's instruments connected outside a run, for the operator's window: connect()
/// identifies each one (configure), poll() takes one reading of each, disconnect() closes them.
/// Given a StartSimulators the session starts the simulators first and points every instrument at
/// them.
/// Each instrument fails on its own: the others still connect and read.
///
/// Thread contract: one thread uses a session (the GUI's worker, never the GUI thread: a silent
/// instrument blocks for its timeout).

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bench/sequencer.h"
#include "bench/simulators.h"
#include "campaign/campaign.h"

namespace tvac::bench {

class InstrumentSession {
 public:
  /// `start_simulators` empty: the campaign's own instruments; else they are started first.
  InstrumentSession(const campaign::Campaign& c, const StartSimulators& start_simulators,
                    double speed = 1.0);
  ~InstrumentSession();
  InstrumentSession(const InstrumentSession&) = delete;
  InstrumentSession& operator=(const InstrumentSession&) = delete;

  std::vector<InstrumentStatus> connect();
  std::vector<InstrumentStatus> poll();
  std::vector<InstrumentStatus> disconnect();
  /// The statuses as of the last call.
  std::vector<InstrumentStatus> statuses() const;

 private:
  campaign::Campaign campaign_;
  Simulators sim_;
  Instruments in_;
  std::map<std::string, std::string> readings_, errors_;
};

}  // namespace tvac::bench
