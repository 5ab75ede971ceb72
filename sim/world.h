#pragma once
/// The one physical world every simulated instrument shares: chamber air and pressure following
/// the set points the chamber simulator receives (lag and rate limits), the payload reacting
/// physically with its own heater controller, the reference probe lagging the air. Time is
/// simulated: advance() moves it on in fixed steps, so a run is deterministic for a seed and
/// the same sequence of set points. Each instrument's noise is a function of the seed, the
/// instrument (and channel) and the step it is read in, not a draw from one shared generator:
/// how often and in what order the instruments are asked changes no reading (a retried
/// request, an instrument served by a thread of its own).

#include <array>
#include <cstdint>

#include "estimator/thermal_model.h"
#include "twin/plant.h"
#include "twin/twin.h"

namespace tvac::sim {

struct WorldConfig {
  twin::TwinConfig twin;  ///< plant, noise, heater controller, mismatch and seed
  double step_s = 0.25;   ///< integration step of the shared plant, simulated seconds
  double ambient_c = 20.0;
  double ambient_kpa = 100.0;
  /// Seed of the instruments' noise; 0: the twin's seed (which also draws the payload's
  /// mismatch). Another noise seed is the same payload measured again.
  std::uint64_t noise_seed = 0;
};

class World {
 public:
  World(const estimator::ThermalModel& model, WorldConfig config);

  /// Moves simulated time on to at least `t_s`, in whole steps.
  void advanceTo(double t_s);
  double now_s() const { return t_s_; }

  // Chamber side (written by the chamber simulator).
  void setAirSetpoint(double c) { inputs_.air_setpoint_c = c; }
  void setPressureSetpoint(double kpa) { inputs_.pressure_setpoint_kpa = kpa; }
  double airSetpoint() const { return inputs_.air_setpoint_c; }
  double pressureSetpoint() const { return inputs_.pressure_setpoint_kpa; }
  double air_c() const { return state_.air_c; }
  double pressure_kpa() const { return state_.pressure_kpa; }

  // Instruments' views, with their own noise.
  double probe_c();             ///< reference probe: lagging, noisy
  double gauge_kpa();           ///< gauge: noisy
  double payloadSensor(int i);  ///< payload node i: noisy, quantised
  /// The heater's power as the payload reports it: the bench's HEAT command while it lasts, else
  /// the payload's own loop.
  double heater_w() const { return heaterCommanded() ? heater_command_w_ : heater_w_; }
  /// A broken heater: the command goes on being computed and reported, nothing is delivered.
  void setHeaterFailed(bool failed) { heater_failed_ = failed; }
  /// Each payload sensor reads this much above its node, K.
  void setSensorOffsets(std::array<double, 4> offset_c) { sensor_offset_c_ = offset_c; }
  /// The bench's HEAT command: the heater at power_w (reported, a known input) until until_s;
  /// the payload's own loop takes over again after it.
  void commandHeater(double power_w, double until_s);
  /// The bench's LOAD command: the test load (a resistor on the mainboard) dissipates power_w
  /// until until_s; not reported (heat the estimator does not know).
  void setTestLoad(double power_w, double until_s);
  bool heaterCommanded() const { return t_s_ < heater_until_s_; }
  bool testLoadOn() const { return t_s_ < load_until_s_ && load_w_ > 0.0; }
  int nodes() const { return plant_.nodes(); }

 private:
  void step();
  void control();
  WorldConfig c_;
  twin::Plant plant_;
  twin::PlantState state_;
  twin::PlantInputs inputs_;
  int control_node_ = 1;
  double t_s_ = 0.0;
  double next_control_s_ = 0.0;
  double heater_w_ = 0.0, c_prev_ = 0.0, e_prev_ = 0.0, e_prev2_ = 0.0;
  bool first_control_ = true;
  bool heater_failed_ = false;
  std::array<double, 4> sensor_offset_c_ = {0.0, 0.0, 0.0, 0.0};
  double heater_command_w_ = 0.0, heater_until_s_ = -1.0;
  double load_w_ = 0.0, load_until_s_ = -1.0;
  int load_node_ = 1;
  /// A standard normal number fixed by the noise seed, the stream (an instrument's channel)
  /// and the current step: the same however often it is asked for.
  double noise(std::uint64_t stream) const;
  std::uint64_t noise_seed_ = 0;
  std::uint64_t steps_ = 0;  // whole steps since the start
};

}  // namespace tvac::sim
