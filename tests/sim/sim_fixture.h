#pragma once
// tvac-sim's engine in a background thread of the test, on real pseudo-terminals in a folder of
// the test's own; the code under test talks to it only over those ptys.

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <map>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "estimator/thermal_model.h"
#include "sim/server.h"

namespace tvac::testing {

class RunningSim {
 public:
  RunningSim(sim::SimOptions o, const std::string& tag)
      : sim_(estimator::ThermalModel::paperTable3(), withDir(std::move(o), tag)) {}

  /// Simulated time (the options must ask for a manual clock).
  void setTime(double t_s) { sim_.server().setTime(t_s); }
  /// setTime() and wait until the simulators have served that instant (lockstep).
  void advanceTo(double t_s) { sim_.server().advanceTo(t_s); }
  std::string link(const std::string& device) const { return sim_.link(device); }

 private:
  static sim::SimOptions withDir(sim::SimOptions o, const std::string& tag) {
    o.dir = (std::filesystem::path(::testing::TempDir()) / ("sim-" + tag)).string();
    return o;
  }
  sim::BackgroundSim sim_;
};

/// The [instruments.*] tables of a campaign whose instruments are this simulator's; `extra`
/// adds lines to a role's table ("reply_timeout_ms = 100"), and may name another driver
/// ("driver = \"espec\"").
inline std::string instrumentTables(const RunningSim& sim,
                                    const std::map<std::string, std::string>& extra = {}) {
  std::string text;
  for (const auto& [role, driver] :
       std::vector<std::pair<std::string, std::string>>{{"chamber", "watlow-f4t"},
                                                        {"gauge", "pfeiffer-tpg"},
                                                        {"reference", "fluke-1529"},
                                                        {"payload", "tvac-payload"}}) {
    const auto more = extra.find(role);
    const bool own_driver =
        more != extra.end() && more->second.find("driver =") != std::string::npos;
    text += "[instruments." + role + "]\n" +
            (own_driver ? std::string() : "driver = \"" + driver + "\"\n") + "connection = \"" +
            (sim.link(role).starts_with("tcp://") ? "" : "pty:") + sim.link(role) + "\"\n" +
            (more != extra.end() ? more->second + "\n" : std::string());
  }
  return text;
}

/// A WAL database is three files: removes them together (else SQLite replays the old log).
inline std::string freshDatabase(const std::string& db) {
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db + suffix);
  return db;
}

}  // namespace tvac::testing
