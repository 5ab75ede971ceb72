#include "estimator/thermal_model.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace tvac::estimator {
namespace {

ThermalParameters twoNodes() {
  ThermalParameters p;
  p.node_names = {"a", "b"};
  p.capacity_j_per_k = Eigen::Vector2d(2.0, 5.0);
  p.conductance_w_per_k = Eigen::Matrix2d{{0.0, 0.3}, {0.3, 0.0}};
  p.air_conductance_w_per_k = Eigen::Vector2d(0.1, 0.2);
  p.heater_node = 0;
  return p;
}

// exp(A t) for A = -C^-1 K with K symmetric, through the symmetric matrix S = C^-1/2 K C^-1/2:
// A = -C^-1/2 S C^1/2, so e^{At} = C^-1/2 V e^{-Λt} V^T C^1/2. Independent of Eigen's expm.
struct Spectral {
  Eigen::VectorXd lambda;  // eigenvalues of A (= -eig(S))
  Eigen::MatrixXd left, right;
};

Spectral spectral(const ThermalModel& m) {
  const auto& p = m.parameters();
  const Eigen::VectorXd s = p.capacity_j_per_k.cwiseSqrt();
  const Eigen::MatrixXd k = conductanceLaplacian(p.conductance_w_per_k);
  const Eigen::MatrixXd sym = s.cwiseInverse().asDiagonal() * k * s.cwiseInverse().asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(sym);
  return {-eig.eigenvalues(), s.cwiseInverse().asDiagonal() * eig.eigenvectors(),
          eig.eigenvectors().transpose() * s.asDiagonal()};
}

TEST(ThermalModel, TwoNodeMatricesEqualTheHandDerivation) {
  const ThermalModel m(twoNodes());
  // c_a dTa/dt = g (Tb - Ta) + d_a + u ; c_b dTb/dt = g (Ta - Tb) + d_b
  const Eigen::Matrix2d a{{-0.3 / 2.0, 0.3 / 2.0}, {0.3 / 5.0, -0.3 / 5.0}};
  EXPECT_TRUE(m.continuous().a.isApprox(a, 1e-15));
  EXPECT_TRUE(m.continuous().b.isApprox(Eigen::Vector2d(1.0 / 2.0, 0.0), 1e-15));
  EXPECT_TRUE(m.continuous().b_d.isApprox(Eigen::Matrix2d{{0.5, 0.0}, {0.0, 0.2}}, 1e-15));
}

TEST(ThermalModel, TwoNodeTimeConstantsAreTheRootsOfTheCharacteristicPolynomial) {
  const ThermalModel m(twoNodes());
  // With the air held: -A_air = C^-1 (L + diag(g_air)) = [[0.4/2, -0.3/2], [-0.3/5, 0.5/5]],
  // trace 0.3, determinant 0.011; the rates are (0.3 +- sqrt(0.09 - 0.044)) / 2.
  const double fast = (0.3 + std::sqrt(0.046)) / 2.0, slow = (0.3 - std::sqrt(0.046)) / 2.0;
  const auto tau = m.timeConstants_s();
  ASSERT_EQ(tau.size(), 2u);
  EXPECT_NEAR(tau[0], 1.0 / fast, 1e-12);
  EXPECT_NEAR(tau[1], 1.0 / slow, 1e-12);
  // The open A of the hand derivation above: 0 (the air is a disturbance) and -(0.15 + 0.06).
  Eigen::VectorXd l = m.eigenvalues().real();
  std::sort(l.begin(), l.end());
  EXPECT_NEAR(l[0], -0.21, 1e-15);
  EXPECT_NEAR(l[1], 0.0, 1e-15);
}

TEST(ThermalModel, Table3MatricesFollowEquation18WithSymmetricConductances) {
  const auto m = ThermalModel::paperTable3();
  const auto& a = m.continuous().a;
  const double c[] = {1.28, 63.6, 185.0, 381.0};
  const double g01 = 3.72e-2, g02 = 3.18e-3, g03 = 9.48e-3, g12 = 3.37e-2, g13 = 7.38e-1,
               g23 = 2.09e-1;
  EXPECT_DOUBLE_EQ(a(0, 0), -(g01 + g02 + g03) / c[0]);
  EXPECT_DOUBLE_EQ(a(0, 1), g01 / c[0]);
  EXPECT_DOUBLE_EQ(a(1, 0), g01 / c[1]);
  // Eq. 17 row 2 prints g12 T2 where g12 T1 belongs; the derivation puts g12 in A(2,1).
  EXPECT_DOUBLE_EQ(a(2, 1), g12 / c[2]);
  EXPECT_DOUBLE_EQ(a(1, 2), g12 / c[1]);
  EXPECT_DOUBLE_EQ(a(1, 1), -(g01 + g12 + g13) / c[1]);
  EXPECT_DOUBLE_EQ(a(2, 2), -(g02 + g12 + g23) / c[2]);
  EXPECT_DOUBLE_EQ(a(3, 3), -(g03 + g13 + g23) / c[3]);
  EXPECT_DOUBLE_EQ(a(3, 2), g23 / c[3]);
  EXPECT_DOUBLE_EQ(m.continuous().b[0], 1.0 / c[0]);
  EXPECT_EQ(m.continuous().b.tail(3).norm(), 0.0);
  for (int i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(m.continuous().b_d(i, i), 1.0 / c[i]);
}

TEST(ThermalModel, Table3EigenvaluesAndTimeConstantsMatchTheReconstruction) {
  const auto m = ThermalModel::paperTable3();
  auto lambda = spectral(m).lambda;
  std::sort(lambda.begin(), lambda.end());
  EXPECT_NEAR(lambda[0], -3.96e-2, 0.005e-2);
  EXPECT_NEAR(lambda[1], -1.40e-2, 0.005e-2);
  EXPECT_NEAR(lambda[2], -1.88e-3, 0.005e-3);
  EXPECT_NEAR(lambda[3], 0.0, 1e-15);  // marginal: the atmosphere sits in d

  const auto tau = m.timeConstants_s();
  ASSERT_EQ(tau.size(), 4u);
  EXPECT_NEAR(tau[0], 25.0, 0.5);
  EXPECT_NEAR(tau[1], 70.0, 1.0);
  EXPECT_NEAR(tau[2], 495.0, 1.0);
  EXPECT_NEAR(tau[3], 5581.0, 2.0);
}

TEST(ThermalModel, InternalConductionConservesHeat) {
  // 1^T C A = 0: heat leaving one node arrives at another.
  const auto m = ThermalModel::paperTable3();
  const Eigen::RowVectorXd flux = m.parameters().capacity_j_per_k.transpose() * m.continuous().a;
  EXPECT_LT(flux.cwiseAbs().maxCoeff(), 1e-16);
}

TEST(ThermalModel, DiscretisationEqualsTheMatrixExponential) {
  const auto m = ThermalModel::paperTable3();
  const auto sp = spectral(m);
  for (double period : {0.1, 4.0, 60.0}) {
    const auto d = m.discretize(period);
    const Eigen::VectorXd e = (sp.lambda * period).array().exp();
    // integral_0^T e^{λs} ds = (e^{λT} - 1) / λ, or T when λ = 0
    Eigen::VectorXd phi(sp.lambda.size());
    for (Eigen::Index i = 0; i < phi.size(); ++i) {
      phi[i] = std::abs(sp.lambda[i]) < 1e-14 ? period : (e[i] - 1.0) / sp.lambda[i];
    }
    const Eigen::MatrixXd ad = sp.left * e.asDiagonal() * sp.right;
    const Eigen::MatrixXd gamma = sp.left * phi.asDiagonal() * sp.right;
    EXPECT_LT((d.a - ad).cwiseAbs().maxCoeff(), 1e-12) << "T = " << period;
    EXPECT_LT((d.b - gamma * m.continuous().b).cwiseAbs().maxCoeff(), 1e-10) << "T = " << period;
    EXPECT_LT((d.b_d - gamma * m.continuous().b_d).cwiseAbs().maxCoeff(), 1e-10)
        << "T = " << period;
  }
}

TEST(ThermalModel, RejectsAsymmetricConductanceNamingBothNodes) {
  auto p = twoNodes();
  p.conductance_w_per_k(1, 0) = 0.4;
  try {
    ThermalModel m(p);
    FAIL() << "accepted an asymmetric model";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("not symmetric"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("node 0 (a)"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("node 1 (b)"), std::string::npos) << e.what();
  }
}

TEST(ThermalModel, RejectsNonPhysicalParameters) {
  auto negative_c = twoNodes();
  negative_c.capacity_j_per_k[1] = -1.0;
  EXPECT_THROW(ThermalModel{negative_c}, std::invalid_argument);
  auto paper_sign = twoNodes();
  paper_sign.conductance_w_per_k = -paper_sign.conductance_w_per_k;
  try {
    ThermalModel m(paper_sign);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("paper prints it negative"), std::string::npos);
  }
  auto heater = twoNodes();
  heater.heater_node = 2;
  EXPECT_THROW(ThermalModel{heater}, std::invalid_argument);
  auto self = twoNodes();
  self.conductance_w_per_k(0, 0) = 0.1;
  EXPECT_THROW(ThermalModel{self}, std::invalid_argument);
}

// The air-linked system at a pressure factor: f = 0 is the isolated payload (A of eq. 18), f = 1
// the air links closed; in between the air links scale, and a payload at the air's temperature
// with the heater off stays there (A x + B [0, T4] = 0 for x = T4 1) at any f.
TEST(ThermalModel, TheAirLinkedSystemScalesTheAirLinksAndConservesEquilibrium) {
  const auto m = ThermalModel::paperTable3();
  const auto& p = m.parameters();
  EXPECT_TRUE(airLinkedSystem(p, 0.0).a.isApprox(m.continuous().a, 1e-12));
  EXPECT_TRUE(airLinkedSystem(p, 1.0).a.isApprox(m.closedAirMatrix(), 1e-12));
  for (double f : {0.3, 0.6, 1.0}) {
    const auto s = airLinkedSystem(p, f);
    for (int i = 0; i < 4; ++i)
      EXPECT_NEAR(s.b(i, 1), f * p.air_conductance_w_per_k[i] / p.capacity_j_per_k[i], 1e-15);
    EXPECT_DOUBLE_EQ(s.b(0, 0), 1.0 / 1.28);
    const Eigen::Vector4d x = Eigen::Vector4d::Constant(-40.0);
    EXPECT_LT((s.a * x + s.b.col(1) * -40.0).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(ThermalModel, RejectsANonPositiveSamplePeriod) {
  EXPECT_THROW(ThermalModel::paperTable3().discretize(0.0), std::invalid_argument);
  EXPECT_THROW(ThermalModel::paperTable3().discretize(-1.0), std::invalid_argument);
}

}  // namespace
}  // namespace tvac::estimator
