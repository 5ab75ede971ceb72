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
  explicit RunningSim(sim::SimOptions o, const std::string& tag)
      : model_(estimator::ThermalModel::paperTable3()) {
    o.dir = (std::filesystem::path(::testing::TempDir()) / ("sim-" + tag)).string();
    server_ = std::make_unique<sim::SimServer>(model_, std::move(o));
    server_->start();
    thread_ = std::thread([this] { server_->run(stop_); });
  }
  ~RunningSim() {
    stop_ = true;
    thread_.join();
  }
  /// Simulated time (the options must ask for a manual clock).
  void setTime(double t_s) { server_->setTime(t_s); }
  /// setTime() and wait until the simulators have served that instant.
  void advanceTo(double t_s) {
    server_->setTime(t_s);
    server_->waitUntilServed(t_s);
  }

  std::string link(const std::string& device) const {
    for (const auto& [name, path] : server_->links()) {
      if (name == device) return path;
    }
    return "";
  }

 private:
  estimator::ThermalModel model_;
  std::unique_ptr<sim::SimServer> server_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace tvac::testing
