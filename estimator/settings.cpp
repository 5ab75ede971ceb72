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
       {&K::manoeuvre_rate_noise_k2_per_s3}},
      {"mode_switch_per_s",
       "kf-switch-rate",
       {0.0, 1.0, "1/s"},
       &K::mode_switch_per_s,
       "kalman: steady/manoeuvre switches per second",
       true,
       {&K::manoeuvre_rate_noise_k2_per_s3}},
      {"rate_decay_s",
       "kf-rate-decay",
       {0.0, 1e5, "s"},
       &K::rate_decay_s,
       "kalman: time constant with which the air's rate relaxes to zero; 0: a trend holds",
       true,
       {&K::rate_decay_s}},
      {"manoeuvre_rate_decay_s",
       "kf-manoeuvre-decay",
       {0.0, 1e5, "s"},
       &K::manoeuvre_rate_decay_s,
       "kalman: the same while the air manoeuvres (two modes); 0: as --kf-rate-decay",
       true,
       {&K::manoeuvre_rate_decay_s, &K::manoeuvre_rate_noise_k2_per_s3}},
      {"heater_efficiency_noise_per_s",
       "kf-heater-noise",
       {0.0, 1.0, "1/s"},
       &K::heater_efficiency_noise_per_s,
       "kalman: heater-efficiency random walk; 0: the heater is taken at its word"},
      {"lag_s",
       "kf-lag",
       {0.0, 3600.0, "s"},
       &K::lag_s,
       "kalman-lag: how far behind its estimates run; 0: the filter's own"},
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
      {"t4_initial_sd_c",
       "kf-t4-initial-sd",
       {0.0, 1000.0, "K", true},
       &K::t4_initial_sd_c,
       "kalman: uncertainty of T4 at the first frame (it starts at the surface reading)"},
      {"rate_initial_sd_c_per_s",
       "kf-rate-initial-sd",
       {0.0, 100.0, "K/s"},
       &K::rate_initial_sd_c_per_s,
       "kalman: uncertainty of the air's rate at the first frame"},
      {"bias_nodes",
       "kf-bias-nodes",
       {0.0, 63.0, ""},
       nullptr,
       "kalman: the nodes with a heat-bias state of their own (0: the heater, 1: the mainboard)",
       false,
       {},
       &K::bias_nodes},
  };
  return kSettings;
}

std::string nodeListText(const std::vector<int>& nodes, std::string_view separator) {
  std::string out;
  for (const int n : nodes) out += (out.empty() ? "" : std::string(separator)) + std::to_string(n);
  return out;
}

std::optional<SettingProblem> kalmanSettingsProblem(const KalmanSettings& s, int model_nodes) {
  for (const auto& row : kalmanSettings()) {
    if (row.isNumber()) {
      const double v = s.*row.field;
      if (!row.range.contains(v))
        return SettingProblem{std::string(row.key), row.range.complaint(v)};
      continue;
    }
    for (const int node : s.*row.nodes) {
      if (node < 0 || node >= model_nodes) {
        return SettingProblem{std::string(row.key), "node " + std::to_string(node) +
                                                        " is not a node of the model (0.." +
                                                        std::to_string(model_nodes - 1) + ")"};
      }
    }
  }
  if (s.manoeuvre_rate_noise_k2_per_s3 > 0.0 && !(s.mode_switch_per_s > 0.0)) {
    return SettingProblem{"mode_switch_per_s",
                          "must be above 0 with a manoeuvre noise (the two-mode filter switches "
                          "between its modes at this rate); or set manoeuvre_rate_noise_k2_per_s3 "
                          "to 0 for one mode"};
  }
  return std::nullopt;
}

}  // namespace tvac::estimator
