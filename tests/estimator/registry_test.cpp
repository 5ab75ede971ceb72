#include "estimator/registry.h"

#include <gtest/gtest.h>

#include <set>

#include "estimator/dob_estimator.h"

namespace tvac::estimator {
namespace {

TEST(EstimatorRegistry, EveryLiveRowBuildsAnEstimatorNamedAfterIt) {
  const auto m = ThermalModel::paperTable3();
  std::set<std::string_view> names;
  for (const auto& kind : estimatorKinds()) {
    EXPECT_TRUE(names.insert(kind.name).second) << "two rows named " << kind.name;
    EXPECT_FALSE(kind.help.empty()) << kind.name;
    EXPECT_EQ(kind.live, kind.make != nullptr) << kind.name << ": live exactly when it has make";
    if (!kind.live) continue;
    EstimatorSettings s;
    s.name = std::string(kind.name);
    const auto est = makeEstimator(s, m, 4.0);
    EXPECT_EQ(est->name(), kind.name);
    const Eigen::Vector4d y(30.0, 10.0, 5.0, 0.0);
    const double e = est->step(1.0, y, 50.0);
    if (est->lagS() > 0.0) {
      // A lagged estimate comes later: none yet, the sample's own at the record's end.
      EXPECT_TRUE(std::isnan(e)) << kind.name;
      est->finishLagged();
      ASSERT_EQ(est->lagged().size(), 1u) << kind.name;
      EXPECT_TRUE(std::isfinite(est->lagged()[0].t4_c)) << kind.name;
    } else {
      EXPECT_TRUE(std::isfinite(e)) << kind.name;
    }
  }
}

TEST(EstimatorRegistry, TheObserverRowsAreTheTwoReadingsOfEquation20) {
  const auto m = ThermalModel::paperTable3();
  for (const auto& [name, variant] : {std::pair{"physical", SensorVariant::kPhysical},
                                      std::pair{"paper", SensorVariant::kPaper}}) {
    EstimatorSettings s;
    s.name = name;
    const auto est = makeEstimator(s, m, 4.0);
    DobT4Estimator direct(m, s, 4.0, variant, name);
    const Eigen::Vector4d y(30.0, 10.0, 5.0, 0.0);
    for (int k = 0; k < 10; ++k) EXPECT_EQ(est->step(1.0, y, 50.0), direct.step(1.0, y)) << name;
  }
}

TEST(EstimatorRegistry, AnUnknownNameListsTheNamesThereAre) {
  EstimatorSettings bad;
  bad.name = "unscented";
  try {
    makeEstimator(bad, ThermalModel::paperTable3(), 4.0);
    FAIL();
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'unscented'"), std::string::npos) << what;
    EXPECT_NE(what.find(estimatorList(true)), std::string::npos) << what;
  }
  EXPECT_EQ(findEstimator("unscented"), nullptr);
}

TEST(EstimatorRegistry, AnOfflineRowIsRefusedLiveAndPointedAtReplay) {
  const auto* smoother = findEstimator(kSmoother);
  ASSERT_NE(smoother, nullptr);
  EXPECT_FALSE(smoother->live);
  const auto why = liveEstimatorProblem(kSmoother);
  ASSERT_TRUE(why);
  EXPECT_NE(why->find("replay"), std::string::npos) << *why;
  EstimatorSettings s;
  s.name = std::string(kSmoother);
  EXPECT_THROW(makeEstimator(s, ThermalModel::paperTable3(), 4.0), std::invalid_argument);
  EXPECT_EQ(estimatorList(true).find(kSmoother), std::string::npos);
  EXPECT_NE(estimatorList(false).find(kSmoother), std::string::npos);
}

TEST(EstimatorRegistry, EachRowBlamesTheKeyOfItsOwnSettings) {
  const auto m = ThermalModel::paperTable3();
  for (const auto& kind : estimatorKinds()) {
    EstimatorSettings ok;
    EXPECT_FALSE(kind.problem(ok, m, 4.0)) << kind.name << ": the defaults must run";
    EstimatorSettings bad;
    if (kind.settings == SettingsKind::kGain) {
      bad.gain_w_per_k_s = Eigen::VectorXd::Constant(3, 0.1);  // three gains for four nodes
      const auto p = kind.problem(bad, m, 4.0);
      ASSERT_TRUE(p) << kind.name;
      EXPECT_EQ(p->key, "gain_w_per_k_s");
    } else {
      bad.kalman.sensor_noise_c = -1.0;
      const auto p = kind.problem(bad, m, 4.0);
      ASSERT_TRUE(p) << kind.name;
      EXPECT_EQ(p->key, "sensor_noise_c");
    }
  }
}

TEST(EstimatorRegistry, TheKalmanFilterSettingsNameTheFilterRow) {
  const auto s = kalmanFilterSettings();
  const auto& kind = estimatorKind(s.name, true);
  EXPECT_EQ(kind.settings, SettingsKind::kKalman);
  EXPECT_TRUE(kind.tuned);
}

}  // namespace
}  // namespace tvac::estimator
