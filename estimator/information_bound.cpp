#include "estimator/information_bound.h"

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <unsupported/Eigen/MatrixFunctions>

namespace tvac::estimator {

std::vector<double> t4BoundSd(const ThermalParameters& model, double pressure_kpa, double period_s,
                              double sensor_sd_c, double node_prior_sd_c,
                              const std::vector<double>& after_s) {
  if (!(period_s > 0.0) || !(sensor_sd_c > 0.0) || !(node_prior_sd_c >= 0.0))
    throw std::invalid_argument("t4BoundSd: a period and a sensor sd > 0, a prior sd >= 0");
  for (std::size_t i = 1; i < after_s.size(); ++i)
    if (!(after_s[i] >= after_s[i - 1]))
      throw std::invalid_argument("t4BoundSd: the times must ascend");
  const double f = model.air_law.value_or(AirLaw{}).factor(pressure_kpa);
  const auto sys = airLinkedSystem(model, f);
  const int n = static_cast<int>(sys.a.rows());
  // The step over one period with T4 held: exp([[A, b4], [0, 0]] dt) = [[A_d, b_d], [0, 1]].
  Eigen::MatrixXd aug = Eigen::MatrixXd::Zero(n + 1, n + 1);
  aug.topLeftCorner(n, n) = sys.a;
  aug.block(0, n, n, 1) = sys.b.col(1);
  const Eigen::MatrixXd e = (aug * period_s).exp();
  const Eigen::MatrixXd ad = e.topLeftCorner(n, n);
  const Eigen::VectorXd bd = e.block(0, n, n, 1);
  // theta = (x_0, T4), or T4 alone when the nodes' start is known exactly.
  const bool known = node_prior_sd_c == 0.0;
  const int p = known ? 1 : n + 1;
  Eigen::MatrixXd info = Eigen::MatrixXd::Zero(p, p);
  if (!known) {
    for (int i = 0; i < n; ++i) info(i, i) = 1.0 / (node_prior_sd_c * node_prior_sd_c);
  }
  Eigen::MatrixXd power = Eigen::MatrixXd::Identity(n, n);  // A_d^k
  Eigen::VectorXd s = Eigen::VectorXd::Zero(n);             // s_k
  Eigen::MatrixXd g(n, p);
  std::vector<double> out;
  const double w = 1.0 / (sensor_sd_c * sensor_sd_c);
  std::size_t next = 0;
  for (long k = 1; next < after_s.size(); ++k) {
    s = ad * s + bd;  // s_k = A_d s_k-1 + b_d
    power = ad * power;
    if (known) {
      g = s;
    } else {
      g.leftCols(n) = power;
      g.col(n) = s;
    }
    info.noalias() += w * g.transpose() * g;
    const double t = static_cast<double>(k) * period_s;
    while (next < after_s.size() && after_s[next] < t + 1e-9 * period_s) {
      if (after_s[next] < period_s - 1e-9 * period_s) {
        out.push_back(std::numeric_limits<double>::infinity());  // no reading yet
      } else {
        const Eigen::MatrixXd cov = info.ldlt().solve(Eigen::MatrixXd::Identity(p, p));
        out.push_back(std::sqrt(cov(p - 1, p - 1)));
      }
      ++next;
    }
  }
  return out;
}

}  // namespace tvac::estimator
