#pragma once
/// The physical envelope of an estimate (docs/estimator.md, section 8.12): the air in a chamber is
/// never colder or warmer than the chamber can make it, so an estimate beyond its range and a
/// margin is the estimator's failure, not the air's. makeEstimator wraps an estimator whose
/// settings give an envelope: such an estimate is reported at the envelope's edge, its sd widened
/// to reach what the estimator said, and an event says so once per excursion.

#include <memory>
#include <string>
#include <vector>

#include "estimator/estimator.h"

namespace tvac::estimator {

/// How far beyond the chamber's range an estimate may go before it is clamped, K: a chamber's
/// own overshoot and its sensors' error, not a failing estimator's.
inline constexpr double kEnvelopeMarginK = 10.0;

/// The same for a smoother's estimates (the whole run's at once): each beyond [min_c, max_c]
/// set to the edge, its sd (when given) widened to reach it. Returns how many were.
std::size_t clampToEnvelope(std::vector<double>& t4_c, std::vector<double>* sd_c, double min_c,
                            double max_c);

class Enveloped final : public Estimator {
 public:
  Enveloped(std::unique_ptr<Estimator> inner, double min_c, double max_c);
  double step(double heater_w, const Eigen::Ref<const Eigen::VectorXd>& node_c,
              double pressure_kpa) override;
  double stepAfter(double dt_s, double heater_w, const Eigen::Ref<const Eigen::VectorXd>& node_c,
                   double pressure_kpa) override;
  double sd() const override;
  void reset() override;
  std::string name() const override { return inner_->name(); }
  std::vector<std::string> takeFlags() override;
  bool takesMissingReadings() const override { return inner_->takesMissingReadings(); }
  double lagS() const override { return inner_->lagS(); }
  const std::vector<Lagged>& lagged() const override;
  void finishLagged() override { inner_->finishLagged(); }
  void setSensorOffsets(const Eigen::VectorXd& offset_c) override {
    inner_->setSensorOffsets(offset_c);
  }
  void awaitSensorOffsets() override { inner_->awaitSensorOffsets(); }

 private:
  double bound(double t4_c);
  std::unique_ptr<Estimator> inner_;
  double min_c_, max_c_;
  double excess_c_ = 0.0;  // |what the estimator said - what is reported|, the last estimate
  bool outside_ = false;
  std::vector<std::string> flags_;
  mutable std::vector<Lagged> lagged_;
};

}  // namespace tvac::estimator
