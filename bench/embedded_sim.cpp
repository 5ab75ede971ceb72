#include "bench/embedded_sim.h"

#include <cstdlib>
#include <filesystem>
#include <stdexcept>

#include "drivers/sim/server.h"
#include "estimator/thermal_model.h"

namespace tvac::bench {
namespace {

std::string makeDir() {
  char tmpl[] = "/tmp/tvac-bench-sim-XXXXXX";
  if (!mkdtemp(tmpl)) throw std::runtime_error("cannot create a folder for the simulators");
  return tmpl;
}

}  // namespace

EmbeddedSim::EmbeddedSim(const Campaign& c, double speed, std::uint64_t seed) : dir_(makeDir()) {
  sim::SimOptions o;
  o.dir = dir_;
  o.speed = speed;
  o.world.twin.seed = seed;
  o.payload_rate_hz = 1.0 / c.payload_period_s;
  if (c.instruments.at("chamber").driver == "espec") o.chamber = sim::ChamberDialect::kEspec;
  // The simulated payload is the simulators' own (Table 3 off by up to 20 %, from the seed), not
  // the model the campaign's estimator uses: calibrating that model must not change the payload.
  sim_ = std::make_unique<sim::BackgroundSim>(estimator::ThermalModel::paperTable3(), o);
}

EmbeddedSim::~EmbeddedSim() {
  sim_.reset();
  std::error_code ec;
  std::filesystem::remove_all(dir_, ec);
}

}  // namespace tvac::bench
