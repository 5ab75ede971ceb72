#include "estimator/registry.h"

#include <cmath>
#include <stdexcept>

#include "estimator/dob_estimator.h"
#include "estimator/envelope.h"
#include "estimator/kalman.h"
#include "estimator/sensor_offsets.h"

namespace tvac::estimator {
namespace {

std::unique_ptr<Estimator> makeObserver(SensorVariant variant, const EstimatorKind& kind,
                                        const EstimatorSettings& s, const ThermalModel& model,
                                        double period_s) {
  return std::make_unique<DobT4Estimator>(model, s, period_s, variant, std::string(kind.name));
}

std::optional<SettingProblem> gainProblem(const EstimatorSettings& s, const ThermalModel& m,
                                          double period_s) {
  if (auto why = observerProblem(m, s.gain_w_per_k_s, period_s))
    return SettingProblem{"gain_w_per_k_s", *why};
  return std::nullopt;
}

std::optional<SettingProblem> kalmanProblem(const EstimatorSettings& s, const ThermalModel& m,
                                            double) {
  return kalmanSettingsProblem(s.kalman, m.size());
}

std::string offlineList() {
  std::string out;
  for (const auto& k : estimatorKinds()) {
    if (!k.live) out += (out.empty() ? "" : ", ") + std::string(k.name);
  }
  return out;
}

}  // namespace

const std::vector<EstimatorKind>& estimatorKinds() {
  static const std::vector<EstimatorKind> kKinds = {
      {"physical",
       "the paper's disturbance observer with the sensor estimator as derived (docs/estimator.md, "
       "sections 2-4)",
       SettingsKind::kGain, true, true, ReportMode::kNone,
       [](const EstimatorKind& k, const EstimatorSettings& s, const ThermalModel& m, double p) {
         return makeObserver(SensorVariant::kPhysical, k, s, m, p);
       },
       gainProblem},
      {"paper",
       "the paper's disturbance observer with eq. 20 as printed (a = 0.25 K/W), for comparison",
       SettingsKind::kGain, true, true, ReportMode::kNone,
       [](const EstimatorKind& k, const EstimatorSettings& s, const ThermalModel& m, double p) {
         return makeObserver(SensorVariant::kPaper, k, s, m, p);
       },
       gainProblem},
      {kKalmanFilter,
       "the augmented-state, two-mode Kalman filter with T4 as a state (docs/estimator.md, "
       "section 6)",
       SettingsKind::kKalman, true, true, ReportMode::kReplay,
       [](const EstimatorKind& k, const EstimatorSettings& s, const ThermalModel& m,
          double p) -> std::unique_ptr<Estimator> {
         return std::make_unique<KalmanT4Estimator>(m, s.kalman, p, std::string(k.name));
       },
       kalmanProblem},
      {kLaggedFilter,
       "the Kalman filter's fixed-lag smoother: each estimate from the samples up to lag_s "
       "(default 60 s) after it, given that much later (docs/estimator.md, section 9)",
       // Not replayed into every report: its backward pass over the window costs lag / period
       // times a filter step's, hours for a day at 10 Hz (section 9).
       SettingsKind::kKalman, true, false, ReportMode::kNone,
       [](const EstimatorKind& k, const EstimatorSettings& s, const ThermalModel& m,
          double p) -> std::unique_ptr<Estimator> {
         return std::make_unique<KalmanT4Estimator>(m, s.kalman, p, std::string(k.name),
                                                    s.kalman.lag_s);
       },
       kalmanProblem},
      {kSmoother,
       "the Kalman filter's fixed-interval (Rauch-Tung-Striebel) smoother: each estimate from the "
       "whole record",
       SettingsKind::kKalman, false, false, ReportMode::kOffline, nullptr, kalmanProblem},
  };
  return kKinds;
}

const EstimatorKind* findEstimator(std::string_view name) {
  for (const auto& k : estimatorKinds())
    if (k.name == name) return &k;
  return nullptr;
}

std::string estimatorList(bool live_only) {
  std::string out;
  for (const auto& k : estimatorKinds()) {
    if (live_only && !k.live) continue;
    out += (out.empty() ? "" : ", ") + std::string(k.name);
  }
  return out;
}

std::optional<std::string> liveEstimatorProblem(std::string_view name) {
  const auto* k = findEstimator(name);
  if (!k) {
    return "unknown estimator '" + std::string(name) + "'; choose one of: " + estimatorList(true) +
           " (and the offline " + offlineList() + " in replay)";
  }
  if (!k->live) {
    return "'" + std::string(name) + "' (" + std::string(k->help) +
           ") needs the whole record, so it runs in replay (tvac-bench replay LOG --estimator " +
           std::string(name) + "), not live";
  }
  return std::nullopt;
}

const EstimatorKind& estimatorKind(std::string_view name, bool live) {
  if (live) {
    if (const auto why = liveEstimatorProblem(name)) throw std::invalid_argument(*why);
  }
  const auto* k = findEstimator(name);
  if (!k) {
    throw std::invalid_argument("unknown estimator '" + std::string(name) +
                                "'; choose one of: " + estimatorList(false));
  }
  return *k;
}

EstimatorSettings kalmanFilterSettings() {
  EstimatorSettings s;
  s.name = std::string(kKalmanFilter);
  return s;
}

std::unique_ptr<Estimator> makeEstimator(const EstimatorSettings& settings,
                                         const ThermalModel& model, double period_s) {
  const auto& kind = estimatorKind(settings.name, true);
  std::unique_ptr<Estimator> out = std::make_unique<OffsetCorrected>(
      kind.make(kind, settings, model, period_s), sensorOffsets(model));
  if (std::isfinite(settings.envelope_min_c) || std::isfinite(settings.envelope_max_c)) {
    if (settings.envelope_min_c >= settings.envelope_max_c)
      throw std::invalid_argument("the estimate's envelope is empty");
    out = std::make_unique<Enveloped>(std::move(out), settings.envelope_min_c,
                                      settings.envelope_max_c);
  }
  return out;
}

void Estimator::awaitSensorOffsets() {
  throw std::logic_error("estimator '" + name() +
                         "' takes no sensor offsets (build it with makeEstimator)");
}

void Estimator::setSensorOffsets(const Eigen::VectorXd&) {
  throw std::logic_error("estimator '" + name() +
                         "' takes no sensor offsets (build it with makeEstimator)");
}

}  // namespace tvac::estimator
