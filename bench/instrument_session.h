#pragma once
/// A campaign's instruments connected outside a run, for the operator's window: connect()
/// identifies each one (configure), poll() takes one reading of each, disconnect() closes them.
/// With `simulate` the session starts the simulators first and points every instrument at them.
/// Each instrument fails on its own: the others still connect and read.
///
/// Thread contract: one thread uses a session (the GUI's worker, never the GUI thread: a silent
/// instrument blocks for its timeout).

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bench/campaign.h"
#include "bench/sequencer.h"

namespace tvac::bench {

class EmbeddedSim;

class InstrumentSession {
 public:
  InstrumentSession(const Campaign& campaign, bool simulate, double speed = 1.0);
  ~InstrumentSession();
  InstrumentSession(const InstrumentSession&) = delete;
  InstrumentSession& operator=(const InstrumentSession&) = delete;

  std::vector<InstrumentStatus> connect();
  std::vector<InstrumentStatus> poll();
  std::vector<InstrumentStatus> disconnect();
  /// The statuses as of the last call.
  std::vector<InstrumentStatus> statuses() const;

 private:
  Campaign campaign_;
  std::unique_ptr<EmbeddedSim> sim_;
  Instruments in_;
  std::map<std::string, std::string> readings_, errors_;
};

}  // namespace tvac::bench
