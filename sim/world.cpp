#include "sim/world.h"

#include <algorithm>
#include <cmath>

namespace tvac::sim {

World::World(const estimator::ThermalModel& model, WorldConfig config)
    : c_(std::move(config)),
      plant_(twin::perturbedParameters(model.parameters(), c_.twin.mismatch, c_.twin.seed),
             c_.twin.chamber, c_.twin.air_pressure_exponent, c_.twin.probe_time_constant_s),
      noise_seed_(c_.noise_seed != 0 ? c_.noise_seed : c_.twin.seed) {
  const auto& names = plant_.payload().node_names;
  control_node_ =
      static_cast<int>(std::find(names.begin(), names.end(), c_.twin.heater.node) - names.begin());
  if (control_node_ >= plant_.nodes()) control_node_ = std::min(1, plant_.nodes() - 1);
  load_node_ = static_cast<int>(std::find(names.begin(), names.end(), "mainboard") - names.begin());
  if (load_node_ >= plant_.nodes()) load_node_ = control_node_;
  state_.air_c = state_.probe_c = c_.ambient_c;
  state_.pressure_kpa = c_.ambient_kpa;
  state_.node_c = Eigen::VectorXd::Constant(plant_.nodes(), c_.ambient_c);
  inputs_.air_setpoint_c = c_.ambient_c;
  inputs_.pressure_setpoint_kpa = c_.ambient_kpa;
  inputs_.heat_load_w = Eigen::VectorXd::Zero(plant_.nodes());
  control();  // the command for the first interval
}

void World::control() {
  // The payload's heater loop runs at its own sample period on its own (noiseless here)
  // measurement: what the payload reports is the command it applied. A command decided at t acts
  // from t on, so a frame stamped t reports the heater power of the interval that follows it.
  const double period = c_.twin.sample_period_s;
  const auto& h = c_.twin.heater;
  const double e = h.setpoint_c - state_.node_c[control_node_];
  if (first_control_) {
    e_prev_ = e_prev2_ = e;
    first_control_ = false;
  }
  double cmd = c_prev_ + h.kp_w_per_k * (e - e_prev_) + h.ki_w_per_k_s * period * e +
               h.kd_w_s_per_k * (e - 2.0 * e_prev_ + e_prev2_) / period;
  cmd = std::clamp(cmd, 0.0, h.max_w);
  c_prev_ = cmd;
  e_prev2_ = e_prev_;
  e_prev_ = e;
  heater_w_ = cmd;
  next_control_s_ += period;
}

void World::commandHeater(double power_w, double until_s) {
  heater_command_w_ = std::clamp(power_w, 0.0, c_.twin.heater.max_w);
  heater_until_s_ = until_s;
}

void World::setTestLoad(double power_w, double until_s) {
  load_w_ = std::max(power_w, 0.0);
  load_until_s_ = until_s;
}

void World::step() {
  inputs_.heater_w = heater_failed_ ? 0.0 : heater_w();
  inputs_.heat_load_w[load_node_] = testLoadOn() ? load_w_ : 0.0;
  plant_.advance(state_, inputs_, c_.step_s);
  ++steps_;
  t_s_ = static_cast<double>(steps_) * c_.step_s;
  if (t_s_ + 1e-9 >= next_control_s_) control();
}

void World::advanceTo(double t_s) {
  while (t_s_ + c_.step_s <= t_s + 1e-12) step();
}

namespace {

// SplitMix64 (Steele, Lea and Flood 2014): a counter-based generator, each output a function of
// its input alone.
std::uint64_t mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

double unitOpen(std::uint64_t bits) {  // (0, 1): never 0, so the logarithm below is finite
  return (static_cast<double>(bits >> 11) + 0.5) * 0x1.0p-53;
}

// The noise streams, one per instrument channel.
constexpr std::uint64_t kProbe = 1, kGauge = 2, kPayload = 16;

}  // namespace

double World::noise(std::uint64_t stream) const {
  const std::uint64_t key = mix(mix(mix(noise_seed_) ^ stream) ^ steps_);
  // Box-Muller on two uniforms drawn from the key.
  const double u1 = unitOpen(mix(key)), u2 = unitOpen(mix(key ^ 0xA5A5A5A5A5A5A5A5ULL));
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

double World::probe_c() { return state_.probe_c + c_.twin.probe_noise_c * noise(kProbe); }

double World::gauge_kpa() {
  return state_.pressure_kpa * (1.0 + c_.twin.gauge_noise_fraction * noise(kGauge));
}

double World::payloadSensor(int i) {
  const double v = state_.node_c[i] +
                   (i < 4 ? sensor_offset_c_[static_cast<std::size_t>(i)] : 0.0) +
                   c_.twin.sensor_noise_c * noise(kPayload + static_cast<std::uint64_t>(i));
  const double q = c_.twin.sensor_quantum_c;
  return q > 0.0 ? std::round(v / q) * q : v;
}

}  // namespace tvac::sim
