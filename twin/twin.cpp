#include "twin/twin.h"

#include <cmath>
#include <random>
#include <stdexcept>

namespace tvac::twin {
namespace {

int nodeIndex(const estimator::ThermalParameters& p, const std::string& name, const char* what) {
  for (std::size_t i = 0; i < p.node_names.size(); ++i) {
    if (p.node_names[i] == name) return static_cast<int>(i);
  }
  std::string known;
  for (const auto& n : p.node_names) known += " " + n;
  throw std::invalid_argument(std::string(what) + ": no model node named '" + name +
                              "'; nodes:" + known);
}

void check(bool ok, const char* field, const char* rule) {
  if (!ok) throw std::invalid_argument(std::string("twin: ") + field + " " + rule);
}

double quantise(double v, double q) { return q > 0.0 ? std::round(v / q) * q : v; }

}  // namespace

estimator::ThermalParameters perturbedParameters(const estimator::ThermalParameters& model,
                                                 double mismatch, std::uint64_t seed) {
  check(mismatch >= 0.0 && mismatch < 1.0, "mismatch", "must be in [0, 1)");
  estimator::ThermalParameters p = model;
  // A stream of its own, so that the draw does not depend on how many samples a run takes.
  std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ULL);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const auto n = p.capacity_j_per_k.size();
  for (Eigen::Index i = 0; i < n; ++i) p.capacity_j_per_k[i] *= 1.0 + mismatch * u(rng);
  for (Eigen::Index i = 0; i < n; ++i) p.air_conductance_w_per_k[i] *= 1.0 + mismatch * u(rng);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = i + 1; j < n; ++j) {
      const double g = p.conductance_w_per_k(i, j) * (1.0 + mismatch * u(rng));
      p.conductance_w_per_k(i, j) = p.conductance_w_per_k(j, i) = g;
    }
  }
  return p;
}

void checkTwinRun(const profiles::Profile& profile, const estimator::ThermalModel& model,
                  const TwinConfig& c) {
  check(c.sample_period_s > 0.0, "sample_period_s", "must be positive");
  check(c.sensor_noise_c >= 0.0 && c.probe_noise_c >= 0.0 && c.gauge_noise_fraction >= 0.0, "noise",
        "must not be negative");
  check(c.sensor_quantum_c >= 0.0, "sensor_quantum_c", "must not be negative");
  check(c.heater.max_w >= 0.0, "heater.max_w", "must not be negative");
  check(c.mismatch >= 0.0 && c.mismatch < 1.0, "mismatch", "must be in [0, 1)");
  check(c.air_pressure_floor >= 0.0 && c.air_pressure_floor <= 1.0, "air_pressure_floor",
        "must be in [0, 1]");
  const auto& p = model.parameters();
  const auto& f = c.faults;
  check(f.stuck_node >= -1 && f.stuck_node < model.size(), "faults.stuck_node",
        "must be a node of the model (or -1 for none)");
  check(f.dropout_fraction >= 0.0 && f.dropout_fraction < 1.0, "faults.dropout_fraction",
        "must be in [0, 1)");
  check(f.gap_s >= 0.0, "faults.gap_s", "must not be negative");
  check(f.sensor_bias_c.size() == 0 || f.sensor_bias_c.size() == model.size(),
        "faults.sensor_bias_c", "must have one value per node");
  nodeIndex(p, c.heater.node, "heater controller");
  for (const auto& d : profile.disturbances) {
    if (d.kind == profiles::DisturbanceKind::kHeatLoad) {
      nodeIndex(p, d.node, ("profile '" + profile.name + "': heat_load disturbance").c_str());
    }
  }
}

void runTwin(const profiles::Profile& profile, const estimator::ThermalModel& model,
             const TwinConfig& c, const std::function<void(const TwinSample&)>& sink) {
  checkTwinRun(profile, model, c);
  const auto truth = perturbedParameters(model.parameters(), c.mismatch, c.seed);
  const Plant plant(truth, c.chamber, c.air_pressure_exponent, c.probe_time_constant_s,
                    c.air_pressure_floor);
  const int n = plant.nodes();
  const int control_node = nodeIndex(truth, c.heater.node, "heater controller");
  std::vector<int> load_node;
  for (const auto& d : profile.disturbances) {
    load_node.push_back(d.kind == profiles::DisturbanceKind::kHeatLoad
                            ? nodeIndex(truth, d.node, "heat_load disturbance")
                            : -1);
  }

  std::mt19937_64 rng(c.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  // The faults draw from a stream of their own: a scenario with dropouts sees the same payload
  // noise as one without.
  std::mt19937_64 fault_rng(c.seed ^ 0xd1b54a32d192ed03ULL);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const auto& faults = c.faults;
  double stuck_value = std::numeric_limits<double>::quiet_NaN();

  PlantState state;
  state.air_c = profile.start_temperature_c;
  state.pressure_kpa = profile.start_pressure_kpa;
  state.node_c = Eigen::VectorXd::Constant(n, profile.start_temperature_c);
  state.probe_c = profile.start_temperature_c;

  profiles::ProfileRunner runner(profile);
  // Control (set-point) updates at 1 s or faster, dividing the sample period evenly.
  const int substeps = std::max(1, static_cast<int>(std::ceil(c.sample_period_s - 1e-9)));
  const double dt = c.sample_period_s / substeps;

  double c_prev = 0.0, e_prev = 0.0, e_prev2 = 0.0;
  bool first = true;
  PlantInputs in;
  in.heat_load_w = Eigen::VectorXd::Zero(n);
  for (long k = 0;; ++k) {
    const double t = static_cast<double>(k) * c.sample_period_s;
    profiles::SetPoint sp = runner.current();

    TwinSample s;
    s.t_s = t;
    s.segment = sp.segment;
    s.node_c.resize(n);
    for (int i = 0; i < n; ++i) {
      const double bias = faults.sensor_bias_c.size() == n ? faults.sensor_bias_c[i] : 0.0;
      s.node_c[i] =
          quantise(state.node_c[i] + bias + c.sensor_noise_c * normal(rng), c.sensor_quantum_c);
    }
    if (faults.stuck_node >= 0 && t >= faults.stuck_from_s) {
      if (std::isnan(stuck_value)) stuck_value = s.node_c[faults.stuck_node];
      s.node_c[faults.stuck_node] = stuck_value;
    }
    s.reference_c = state.probe_c + c.probe_noise_c * normal(rng);
    s.pressure_kpa = state.pressure_kpa * (1.0 + c.gauge_noise_fraction * normal(rng));
    s.air_setpoint_c = sp.temperature_c;
    s.pressure_setpoint_kpa = sp.pressure_kpa;
    s.air_true_c = state.air_c;

    // The payload's heater loop runs on its own measurement of the control node.
    const double e = c.heater.setpoint_c - s.node_c[control_node];
    if (first) {
      e_prev = e_prev2 = e;
      first = false;
    }
    double cmd = c_prev + c.heater.kp_w_per_k * (e - e_prev) +
                 c.heater.ki_w_per_k_s * c.sample_period_s * e +
                 c.heater.kd_w_s_per_k * (e - 2.0 * e_prev + e_prev2) / c.sample_period_s;
    cmd = std::clamp(cmd, 0.0, c.heater.max_w);
    c_prev = cmd;
    e_prev2 = e_prev;
    e_prev = e;
    in.heater_w = cmd;
    in.heat_load_w.setZero();
    for (std::size_t d = 0; d < profile.disturbances.size(); ++d) {
      const auto& dist = profile.disturbances[d];
      if (!dist.activeAt(t)) continue;
      if (dist.kind == profiles::DisturbanceKind::kHeaterPower) {
        in.heater_w = dist.power_w;
      } else {
        in.heat_load_w[load_node[d]] += dist.power_w;
      }
    }
    s.heater_w = in.heater_w;
    s.unmodelled_heat_w = in.heat_load_w.sum();
    if (t >= faults.heater_open_from_s) in.heater_w = 0.0;  // the command is still reported
    s.heater_delivered_w = in.heater_w;
    const bool in_gap =
        faults.gap_s > 0.0 && t >= faults.gap_from_s && t < faults.gap_from_s + faults.gap_s;
    const bool dropped =
        faults.dropout_fraction > 0.0 && uniform(fault_rng) < faults.dropout_fraction;
    if (in_gap || dropped) {
      // The bench never saw this frame (the payload's own loop ran on regardless).
      s.node_c.setConstant(std::numeric_limits<double>::quiet_NaN());
      s.heater_w = std::numeric_limits<double>::quiet_NaN();
    }
    sink(s);

    if (sp.finished) break;
    if (t >= c.max_duration_s) {
      throw std::runtime_error("profile '" + profile.name + "': segment '" +
                               profile.segments[sp.segment].name + "' did not finish within " +
                               std::to_string(c.max_duration_s) +
                               " s (a guaranteed soak whose band the air never reaches?)");
    }
    for (int j = 0; j < substeps; ++j) {
      in.air_setpoint_c = sp.temperature_c;
      in.pressure_setpoint_kpa = sp.pressure_kpa;
      plant.advance(state, in, dt);
      sp = runner.advance(dt, state.air_c);
    }
  }
}

}  // namespace tvac::twin
