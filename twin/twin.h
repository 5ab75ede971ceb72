#pragma once
/// The offline payload twin: a chamber profile run on the simulated plant, sampled the way the
/// bench would see it (noisy, quantised payload sensors; a lagging, noisy reference probe; a
/// pressure gauge), with the payload's own heater controller in the loop. Seeded: the same
/// profile, configuration and seed give the same samples.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "estimator/thermal_model.h"
#include "profiles/chamber_profile.h"
#include "twin/plant.h"

namespace tvac::twin {

/// The payload's heater controller (paper eq. 8-10) in velocity form on one node:
///   c[k] = c[k-1] + K_p (e[k] - e[k-1]) + K_i T e[k] + K_d (e[k] - 2 e[k-1] + e[k-2]) / T
///   u[k] = clamp(c[k], 0, max_w)           (F_2 = 0: the payload does not feed d̂ forward)
struct HeaterController {
  std::string node = "mainboard";
  double setpoint_c = 5.0;
  double kp_w_per_k = 0.5;
  double ki_w_per_k_s = 0.01;
  double kd_w_s_per_k = 0.0;
  double max_w = 4.0;
};

/// How the payload misbehaves (the scenario suite's faults, docs/estimator.md section 8). Each is
/// off by default.
struct PayloadFaults {
  /// This node's sensor repeats the reading it gave at stuck_from_s for the rest of the run.
  int stuck_node = -1;
  double stuck_from_s = 0.0;
  /// Each frame is lost (every node reading and the heater report NaN: the bench missed it) with
  /// this probability, and every frame in [gap_from_s, gap_from_s + gap_s).
  double dropout_fraction = 0.0;
  double gap_from_s = 0.0;
  double gap_s = 0.0;
  /// A constant offset per node sensor, K (empty: none).
  Eigen::VectorXd sensor_bias_c;
  /// From this time on the heater delivers nothing while the payload still reports its command
  /// (an open circuit). NaN: never.
  double heater_open_from_s = std::numeric_limits<double>::quiet_NaN();
};

struct TwinConfig {
  double sample_period_s = 4.0;  ///< the payload's and the bench's sample period (paper: 0.25 Hz)
  std::uint64_t seed = 1;
  /// Truth = model with every capacity and conductance scaled by 1 + mismatch * U(-1, 1).
  double mismatch = 0.2;
  /// g_i4 scales as (p / 101.325 kPa)^n; 0.317 gives 0.6 at 20 kPa. 0 turns it off.
  double air_pressure_exponent = 0.317;
  /// A floor f of the air conductances that does not thin out with pressure (radiation):
  /// g_i4(p) = g_i4 (f + (1 - f) (p / 101.325 kPa)^n). 0: the estimator's pure power law.
  double air_pressure_floor = 0.0;
  double sensor_noise_c = 0.1;       ///< payload sensors, standard deviation
  double sensor_quantum_c = 0.0625;  ///< payload sensors' resolution; 0 for none
  double probe_time_constant_s = 8.0;
  double probe_noise_c = 0.05;
  double gauge_noise_fraction = 0.002;
  ChamberDynamics chamber;
  HeaterController heater;
  PayloadFaults faults;
  /// A guaranteed soak that never reaches its band stops the run after this long.
  double max_duration_s = 4.0 * 3600.0;
};

/// One sample as the bench would record it.
struct TwinSample {
  double t_s = 0.0;
  int segment = 0;
  Eigen::VectorXd node_c;     ///< measured payload temperatures T0..T(N-1); NaN: frame lost
  double heater_w = 0.0;      ///< heater power reported for the next period; NaN: frame lost
  double reference_c = 0.0;   ///< reference probe (T4 reference)
  double pressure_kpa = 0.0;  ///< gauge
  double air_setpoint_c = 0.0;
  double pressure_setpoint_kpa = 0.0;
  double air_true_c = 0.0;  ///< the air itself (not measurable on a real bench)
  double unmodelled_heat_w = 0.0;
  double heater_delivered_w = 0.0;  ///< what the heater really gives (an open circuit: 0)
};

/// The true payload: `model` with the configured mismatch drawn from the seed.
estimator::ThermalParameters perturbedParameters(const estimator::ThermalParameters& model,
                                                 double mismatch, std::uint64_t seed);

/// Checks that the profile's disturbances name nodes of the model and that the configuration is
/// sound, without running anything. runTwin() does the same first.
void checkTwinRun(const profiles::Profile& profile, const estimator::ThermalModel& model,
                  const TwinConfig& config);

/// Runs `profile` on the twin whose estimator-side model is `model`, calling `sink` for every
/// sample from t = 0 to the end of the profile. Throws std::invalid_argument for a bad
/// configuration (naming the field) and std::runtime_error if a guaranteed soak never settles.
void runTwin(const profiles::Profile& profile, const estimator::ThermalModel& model,
             const TwinConfig& config, const std::function<void(const TwinSample&)>& sink);

}  // namespace tvac::twin
