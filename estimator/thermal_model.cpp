#include "estimator/thermal_model.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <unsupported/Eigen/MatrixFunctions>

namespace tvac::estimator {
namespace {

[[noreturn]] void fail(const std::string& what) {
  throw std::invalid_argument("thermal model: " + what);
}

std::string nodeLabel(const ThermalParameters& p, int i) {
  std::ostringstream s;
  s << "node " << i;
  if (i < static_cast<int>(p.node_names.size()) && !p.node_names[i].empty()) {
    s << " (" << p.node_names[i] << ")";
  }
  return s.str();
}

void validate(ThermalParameters& p) {
  const auto n = p.capacity_j_per_k.size();
  if (n < 1) fail("needs at least one node");
  if (p.node_names.empty()) {
    for (Eigen::Index i = 0; i < n; ++i) p.node_names.push_back("T" + std::to_string(i));
  }
  if (static_cast<Eigen::Index>(p.node_names.size()) != n) {
    fail(std::to_string(p.node_names.size()) + " node names for " + std::to_string(n) + " nodes");
  }
  if (p.conductance_w_per_k.rows() != n || p.conductance_w_per_k.cols() != n) {
    fail("conductance matrix must be " + std::to_string(n) + " x " + std::to_string(n));
  }
  if (p.air_conductance_w_per_k.size() != n) {
    fail("needs one air conductance per node (" + std::to_string(n) + ")");
  }
  if (p.air_law) {
    if (!(p.air_law->exponent >= 0.0 && p.air_law->exponent <= 2.0)) {
      fail("the air law's pressure exponent must be in [0, 2]");
    }
    if (!(p.air_law->floor >= 0.0 && p.air_law->floor <= 1.0)) {
      fail("the air law's floor must be in [0, 1]");
    }
  }
  if (p.sensor_offset_c.size() != 0 && p.sensor_offset_c.size() != n) {
    fail("needs one sensor offset per node (" + std::to_string(n) + ") or none");
  }
  if (p.sensor_offset_sd_c.size() != p.sensor_offset_c.size()) {
    fail("needs one sensor offset sd per sensor offset");
  }
  for (Eigen::Index i = 0; i < p.sensor_offset_c.size(); ++i) {
    if (!(std::abs(p.sensor_offset_c[i]) <= kMaxSensorOffsetC)) {
      fail("sensor offset of " + nodeLabel(p, static_cast<int>(i)) +
           " must be within +-5 K (more is a wrong sensor or channel), got " +
           std::to_string(p.sensor_offset_c[i]) + " K");
    }
    if (!(p.sensor_offset_sd_c[i] >= 0.0 && std::isfinite(p.sensor_offset_sd_c[i]))) {
      fail("sensor offset sd of " + nodeLabel(p, static_cast<int>(i)) +
           " must be non-negative and finite");
    }
  }
  if (p.heater_node < 0 || p.heater_node >= n) {
    fail("heater node " + std::to_string(p.heater_node) + " is not one of the " +
         std::to_string(n) + " nodes");
  }
  for (int i = 0; i < n; ++i) {
    const double c = p.capacity_j_per_k[i];
    if (!std::isfinite(c) || c <= 0.0) {
      fail("capacity of " + nodeLabel(p, i) + " must be positive and finite, got " +
           std::to_string(c) + " J/K");
    }
    const double ga = p.air_conductance_w_per_k[i];
    if (!std::isfinite(ga) || ga < 0.0) {
      fail("air conductance of " + nodeLabel(p, i) +
           " must be a non-negative magnitude (the paper prints it negative), got " +
           std::to_string(ga) + " W/K");
    }
    if (p.conductance_w_per_k(i, i) != 0.0) {
      fail("self-conductance g_" + std::to_string(i) + std::to_string(i) + " must be zero");
    }
    for (int j = i + 1; j < n; ++j) {
      const double gij = p.conductance_w_per_k(i, j);
      const double gji = p.conductance_w_per_k(j, i);
      if (!std::isfinite(gij) || gij < 0.0 || !std::isfinite(gji) || gji < 0.0) {
        fail("conductance between " + nodeLabel(p, i) + " and " + nodeLabel(p, j) +
             " must be a non-negative magnitude (the paper prints it negative)");
      }
      if (std::abs(gij - gji) > 1e-12 * std::max(std::abs(gij), std::abs(gji))) {
        fail("conductance between " + nodeLabel(p, i) + " and " + nodeLabel(p, j) +
             " is not symmetric (g_ij = " + std::to_string(gij) +
             ", g_ji = " + std::to_string(gji) + "); energy conservation needs g_ij = g_ji");
      }
    }
  }
}

}  // namespace

double AirLaw::factor(double pressure_kpa) const {
  const double law = std::pow(std::max(pressure_kpa, 0.1) / kReferencePressureKpa, exponent);
  return floor + (1.0 - floor) * law;
}

Eigen::MatrixXd conductanceLaplacian(const Eigen::MatrixXd& g) {
  Eigen::MatrixXd l = -g;
  l.diagonal() = g.rowwise().sum();
  return l;
}

Eigen::MatrixXd zeroOrderHold(const Eigen::MatrixXd& f, const Eigen::MatrixXd& h, double period_s) {
  if (!(period_s > 0.0) || !std::isfinite(period_s)) {
    throw std::invalid_argument("sample period must be positive and finite, got " +
                                std::to_string(period_s) + " s");
  }
  const auto n = f.rows();
  const auto m = h.cols();
  Eigen::MatrixXd aug = Eigen::MatrixXd::Zero(n + m, n + m);
  aug.topLeftCorner(n, n) = f * period_s;
  aug.topRightCorner(n, m) = h * period_s;
  const Eigen::MatrixXd e = aug.exp();
  return e.topRows(n);
}

ThermalModel::ThermalModel(ThermalParameters params) : params_(std::move(params)) {
  validate(params_);
  const auto n = size();
  const Eigen::VectorXd inv_c = params_.capacity_j_per_k.cwiseInverse();
  continuous_.a = -(inv_c.asDiagonal() * conductanceLaplacian(params_.conductance_w_per_k));
  continuous_.b = Eigen::VectorXd::Zero(n);
  continuous_.b[params_.heater_node] = inv_c[params_.heater_node];
  continuous_.b_d = inv_c.asDiagonal();

  // Stability: with g >= 0 and symmetric, A_air is similar to a symmetric negative
  // semi-definite matrix; check it anyway so that a future relaxation cannot slip through.
  const Eigen::VectorXd sqrt_c = params_.capacity_j_per_k.cwiseSqrt();
  const Eigen::MatrixXd k = conductanceLaplacian(params_.conductance_w_per_k) +
                            Eigen::MatrixXd(params_.air_conductance_w_per_k.asDiagonal());
  const Eigen::MatrixXd sym =
      sqrt_c.cwiseInverse().asDiagonal() * k * sqrt_c.cwiseInverse().asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(sym);
  if (eig.eigenvalues().minCoeff() < -1e-12) {
    fail("A is unstable (an eigenvalue of A with the air links closed is positive)");
  }
}

ThermalModel ThermalModel::paperTable3() {
  ThermalParameters p;
  p.node_names = {"heater", "mainboard", "enclosed_air", "surface"};
  p.capacity_j_per_k = Eigen::Vector4d(1.28e+0, 6.36e+1, 1.85e+2, 3.81e+2);
  Eigen::Matrix4d g = Eigen::Matrix4d::Zero();
  auto set = [&](int i, int j, double v) { g(i, j) = g(j, i) = v; };
  set(0, 1, 3.72e-2);
  set(0, 2, 3.18e-3);
  set(0, 3, 9.48e-3);
  set(1, 2, 3.37e-2);
  set(1, 3, 7.38e-1);
  set(2, 3, 2.09e-1);
  p.conductance_w_per_k = g;
  p.air_conductance_w_per_k = Eigen::Vector4d(2.63e-4, 7.28e-3, 2.00e-2, 8.63e-2);
  p.heater_node = 0;
  return ThermalModel(std::move(p));
}

Eigen::MatrixXd ThermalModel::closedAirMatrix() const { return airLinkedSystem(params_, 1.0).a; }

Eigen::VectorXcd ThermalModel::eigenvalues() const {
  return Eigen::EigenSolver<Eigen::MatrixXd>(continuous_.a, false).eigenvalues();
}

std::vector<double> ThermalModel::timeConstants_s() const {
  const Eigen::VectorXcd l =
      Eigen::EigenSolver<Eigen::MatrixXd>(closedAirMatrix(), false).eigenvalues();
  std::vector<double> out;
  for (const auto& v : l) out.push_back(-1.0 / v.real());
  std::sort(out.begin(), out.end());
  return out;
}

AirLinkedSystem airLinkedSystem(const ThermalParameters& p, double air_factor) {
  const auto n = static_cast<int>(p.capacity_j_per_k.size());
  const Eigen::VectorXd inv_c = p.capacity_j_per_k.cwiseInverse();
  const Eigen::VectorXd g4 = p.air_conductance_w_per_k * air_factor;
  AirLinkedSystem s;
  s.a = -(inv_c.asDiagonal() *
          (conductanceLaplacian(p.conductance_w_per_k) + Eigen::MatrixXd(g4.asDiagonal())));
  s.b = Eigen::MatrixXd::Zero(n, 2);
  s.b(p.heater_node, 0) = inv_c[p.heater_node];
  s.b.col(1) = inv_c.cwiseProduct(g4);
  return s;
}

DiscreteSystem ThermalModel::discretize(double period_s) const {
  const auto n = size();
  Eigen::MatrixXd inputs(n, n + 1);
  inputs.col(0) = continuous_.b;
  inputs.rightCols(n) = continuous_.b_d;
  const Eigen::MatrixXd zoh = zeroOrderHold(continuous_.a, inputs, period_s);
  DiscreteSystem d;
  d.period_s = period_s;
  d.a = zoh.leftCols(n);
  d.b = zoh.col(n);
  d.b_d = zoh.rightCols(n);
  return d;
}

Eigen::VectorXd ThermalModel::airHeatFlow(const Eigen::VectorXd& x_c, double t4_c) const {
  return params_.air_conductance_w_per_k.cwiseProduct(
      (Eigen::VectorXd::Constant(size(), t4_c) - x_c));
}

}  // namespace tvac::estimator
