#include "estimator/disturbance_observer.h"

#include <gtest/gtest.h>

#include <Eigen/LU>

#include "estimator/dob_estimator.h"

namespace tvac::estimator {
namespace {

// The true plant with the air link closed, discretised exactly:
//   dx/dt = A_air x + B u + C^-1 g4 T4     (T4 and u held over each period)
struct ExactPlant {
  Eigen::MatrixXd phi;
  Eigen::MatrixXd gamma;  // columns: u, T4
  Eigen::VectorXd g4;
  ExactPlant(const ThermalModel& m, double period) {
    Eigen::MatrixXd h(m.size(), 2);
    h.col(0) = m.continuous().b;
    h.col(1) =
        m.parameters().air_conductance_w_per_k.cwiseQuotient(m.parameters().capacity_j_per_k);
    const Eigen::MatrixXd zoh = zeroOrderHold(m.closedAirMatrix(), h, period);
    phi = zoh.leftCols(m.size());
    gamma = zoh.rightCols(2);
    g4 = m.parameters().air_conductance_w_per_k;
  }
  Eigen::VectorXd step(const Eigen::VectorXd& x, double u, double t4) const {
    return phi * x + gamma.col(0) * u + gamma.col(1) * t4;
  }
  // Steady state of dx/dt = 0 at heater power u and atmosphere t4.
  Eigen::VectorXd steady(const ThermalModel& m, double u, double t4) const {
    const Eigen::MatrixXd a = m.closedAirMatrix();
    const Eigen::VectorXd rhs =
        -(m.continuous().b * u + g4.cwiseQuotient(m.parameters().capacity_j_per_k) * t4);
    return a.lu().solve(rhs);
  }
};

TEST(DisturbanceObserver, ConvergesToAConstantTrueDisturbance) {
  const auto m = ThermalModel::paperTable3();
  const double period = 4.0;
  const auto sys = m.discretize(period);
  // Constant heat into each node that, with the heater, sums to zero: A is marginal (the air
  // sits in d), so any net heat would ramp the plant and the measurement with it.
  const double u = 1.5;
  const Eigen::Vector4d d(0.01, 0.2, -0.3, -1.41);
  DisturbanceObserver dob(m, Eigen::VectorXd::Constant(1, 0.05), period,
                          InitialState::kFirstMeasurement);
  Eigen::VectorXd x = Eigen::Vector4d(20, 18, 15, 10);
  for (int k = 0; k < 40000; ++k) {
    dob.update(u, x);
    x = sys.a * x + sys.b * u + sys.b_d * d;
  }
  EXPECT_LT((dob.disturbance() - d).cwiseAbs().maxCoeff(), 1e-6) << dob.disturbance();
  EXPECT_LT(dob.spectralRadius(), 1.0);
}

TEST(DobT4Estimator, RecoversT4ExactlyWhenModelEqualsPlantWithoutNoise) {
  const auto m = ThermalModel::paperTable3();
  const double period = 4.0;
  const ExactPlant plant(m, period);
  DobT4Estimator est(m, EstimatorSettings{}, period, SensorVariant::kPhysical, "physical");
  // Start in equilibrium at -10 °C, then the atmosphere steps to -30 °C and stays.
  Eigen::VectorXd x = plant.steady(m, 0.5, -10.0);
  double t4_hat = est.step(0.5, x);
  EXPECT_NEAR(t4_hat, -10.0, 1e-9) << "started from a steady measurement";
  for (int k = 0; k < 40000; ++k) {
    x = plant.step(x, 0.5, -30.0);
    t4_hat = est.step(0.5, x);
  }
  EXPECT_NEAR(t4_hat, -30.0, 1e-6);
}

TEST(DobT4Estimator, ZeroInitialStateStartsAtZeroAsThePaperDid) {
  const auto m = ThermalModel::paperTable3();
  EstimatorSettings s;
  s.initial = InitialState::kZero;
  DobT4Estimator est(m, s, 4.0, SensorVariant::kPhysical, "physical");
  const ExactPlant plant(m, 4.0);
  const Eigen::VectorXd x = plant.steady(m, 2.0, 20.0);  // heater on: nodes differ
  // x̂ = 0, d̂ = 0: the physical estimate is the g4-weighted mean of y alone.
  const double expected = m.parameters().air_conductance_w_per_k.dot(x) / m.totalAirConductance();
  EXPECT_NEAR(est.step(2.0, x), expected, 1e-12);
  EXPECT_GT(std::abs(expected - 20.0), 0.5);
}

TEST(DobT4Estimator, ResetStartsOverFromTheNextMeasurement) {
  const auto m = ThermalModel::paperTable3();
  DobT4Estimator est(m, EstimatorSettings{}, 4.0, SensorVariant::kPhysical, "physical");
  const ExactPlant plant(m, 4.0);
  const Eigen::VectorXd hot = plant.steady(m, 0.0, 30.0);
  const Eigen::VectorXd cold = plant.steady(m, 0.0, -30.0);
  est.step(0.0, hot);
  est.reset();
  EXPECT_NEAR(est.step(0.0, cold), -30.0, 1e-9);
}

TEST(DisturbanceObserver, RejectsBadGains) {
  const auto m = ThermalModel::paperTable3();
  EXPECT_THROW(DisturbanceObserver(m, Eigen::VectorXd::Constant(1, 0.0), 4.0),
               std::invalid_argument);
  EXPECT_THROW(DisturbanceObserver(m, Eigen::VectorXd::Constant(1, -0.1), 4.0),
               std::invalid_argument);
  EXPECT_THROW(DisturbanceObserver(m, Eigen::VectorXd::Constant(3, 0.1), 4.0),
               std::invalid_argument);
  EXPECT_NO_THROW(DisturbanceObserver(m, Eigen::Vector4d(0.01, 0.05, 0.05, 0.1), 4.0));
}

}  // namespace
}  // namespace tvac::estimator

namespace tvac::estimator {
namespace {

double slowestDecayRate(const Eigen::VectorXcd& poles) {
  double slowest = -1e300;
  for (const auto& p : poles) slowest = std::max(slowest, p.real());
  return -slowest;
}

TEST(DisturbanceObserver, PolesAreStableAndTheirDecayIsSetByThePlantNotTheGain) {
  // docs/estimator.md: nothing feeds y into x̂, so raising G speeds no mode up; it only raises
  // the frequencies and lowers the damping.
  const auto m = ThermalModel::paperTable3();
  const auto low = observerPoles(m, Eigen::VectorXd::Constant(1, 0.05));
  const auto high = observerPoles(m, Eigen::VectorXd::Constant(1, 2.5));
  EXPECT_GT(slowestDecayRate(low), 0.0);
  EXPECT_GT(slowestDecayRate(high), 0.0);
  EXPECT_NEAR(1.0 / slowestDecayRate(low), 1535.0, 5.0);
  EXPECT_NEAR(slowestDecayRate(high) / slowestDecayRate(low), 1.0, 0.03);
  double max_freq_low = 0, max_freq_high = 0;
  for (const auto& p : low) max_freq_low = std::max(max_freq_low, p.imag());
  for (const auto& p : high) max_freq_high = std::max(max_freq_high, p.imag());
  EXPECT_GT(max_freq_high, 0.785);  // above the Nyquist rate of 0.25 Hz sampling, rad/s
  EXPECT_LT(max_freq_low, 0.785);
}

}  // namespace
}  // namespace tvac::estimator
