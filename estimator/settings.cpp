#include "estimator/settings.h"

namespace tvac::estimator {

const std::vector<KalmanSetting>& kalmanSettings() {
  using K = KalmanSettings;
  static const std::vector<KalmanSetting> kSettings = {
      {"node_noise_k2_per_s",
       "kf-node-noise",
       {0.0, 1.0, "K^2/s"},
       &K::node_noise_k2_per_s,
       "kalman: node process noise",
       true},
      {"rate_noise_k2_per_s3",
       "kf-rate-noise",
       {0.0, 1.0, "K^2/s^3"},
       &K::rate_noise_k2_per_s3,
       "kalman: T4 rate process noise (steady air)",
       true},
      {"bias_noise_w2_per_s",
       "kf-bias-noise",
       {0.0, 100.0, "W^2/s"},
       &K::bias_noise_w2_per_s,
       "kalman: heat-bias process noise on heater and mainboard",
       true},
      {"manoeuvre_rate_noise_k2_per_s3",
       "kf-manoeuvre-noise",
       {0.0, 1.0, "K^2/s^3"},
       &K::manoeuvre_rate_noise_k2_per_s3,
       "kalman: T4 rate noise while the air manoeuvres; 0: one mode",
       true,
       &K::manoeuvre_rate_noise_k2_per_s3},
      {"mode_switch_per_s",
       "kf-switch-rate",
       {0.0, 1.0, "1/s", true},
       &K::mode_switch_per_s,
       "kalman: steady/manoeuvre switches per second",
       true,
       &K::manoeuvre_rate_noise_k2_per_s3},
      {"heater_efficiency_noise_per_s",
       "kf-heater-noise",
       {0.0, 1.0, "1/s"},
       &K::heater_efficiency_noise_per_s,
       "kalman: heater-efficiency random walk; 0: the heater is taken at its word"},
      {"gate_sd",
       "kf-gate",
       {0.0, 100.0, "sd"},
       &K::gate_sd,
       "kalman: readings this many sd off their prediction are left out; 0: no gate"},
      {"sensor_noise_c",
       "kf-sensor-noise",
       {0.0, 10.0, "K", true},
       &K::sensor_noise_c,
       "kalman: node sensor noise"},
      {"pressure_exponent",
       "kf-pressure-exponent",
       {0.0, 2.0, ""},
       &K::pressure_exponent,
       "kalman: air conductance ~ (p/101.325 kPa)^N"},
  };
  return kSettings;
}

}  // namespace tvac::estimator
