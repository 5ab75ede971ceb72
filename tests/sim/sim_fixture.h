#pragma once
// tvac-sim's engine in a background thread of the test, on real pseudo-terminals in a folder of
// the test's own; the code under test talks to it only over those ptys.

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <thread>

#include "drivers/sim/server.h"
#include "estimator/thermal_model.h"

namespace tvac::testing {

class RunningSim {
 public:
  RunningSim(sim::SimOptions o, const std::string& tag)
      : sim_(estimator::ThermalModel::paperTable3(), withDir(std::move(o), tag)) {}

  /// Simulated time (the options must ask for a manual clock).
  void setTime(double t_s) { sim_.server().setTime(t_s); }
  /// setTime() and wait until the simulators have served that instant.
  void advanceTo(double t_s) {
    sim_.server().setTime(t_s);
    sim_.server().waitUntilServed(t_s);
  }
  std::string link(const std::string& device) const { return sim_.link(device); }

 private:
  static sim::SimOptions withDir(sim::SimOptions o, const std::string& tag) {
    o.dir = (std::filesystem::path(::testing::TempDir()) / ("sim-" + tag)).string();
    return o;
  }
  sim::BackgroundSim sim_;
};

}  // namespace tvac::testing
