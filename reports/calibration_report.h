#pragma once
/// The calibration report (`tvac-bench calibrate`; docs/estimator.md, section 7.4): the artefact
/// a test engineer files with the payload. Each parameter with its prior, fit and sd; each node's
/// residuals over the fitted runs, plotted; the held-out runs per node against the prior; the
/// filter's settings and the scenario suite before and after tuning; the verdict. Plain data
/// (no solver types, no Qt): the CLI fills it, the document and JSON writers read it.

#include <optional>
#include <string>
#include <vector>

#include "estimator/io/model_file.h"
#include "reports/decimate.h"
#include "reports/document.h"

namespace tvac::reports {

struct CalibrationReport {
  std::string prior_model;  ///< the start model's name
  std::string created_utc, software_version;
  std::vector<std::string> runs, holdout;
  std::vector<std::pair<std::string, std::string>> facts;  ///< law choice, noise, times, ...
  struct Parameter {
    std::string name;
    double prior = 0.0, prior_sd = 0.0, value = 0.0, sd = 0.0;
    std::string flag;
  };
  std::vector<Parameter> parameters;
  /// Each node's fit and held-out RMSE, as the model file's [fit] keeps them.
  using Node = estimator::FitRecord::Node;
  std::vector<Node> nodes;
  /// One plot per fitted run: each node's residual (reading - simulation), K.
  struct RunResiduals {
    std::string run;
    std::vector<std::string> nodes;
    std::vector<Trace> traces;  ///< one per node, decimated
  };
  std::vector<RunResiduals> residuals;
  struct Setting {
    std::string name;
    double start = 0.0, tuned = 0.0;
  };
  std::vector<Setting> settings;
  struct SuiteRow {
    std::string scenario;
    double before_c = 0.0, after_c = 0.0;
  };
  std::vector<SuiteRow> suite;
  std::string suite_payloads;  ///< how the suite's payloads were drawn
  bool accepted = false;
  /// Identification refused its own fit (a held-out node worse than the prior) and the prior
  /// was kept, the filter tuned on it: files written all the same (accepted is false).
  bool prior_kept = false;
  std::string verdict_detail;      ///< why refused, or what was written
  std::vector<std::string> files;  ///< the model and settings written (when accepted)
};

Document calibrationDocument(const CalibrationReport& report);

/// JSON, schema "tvac-calibration/1" (docs/formats.md).
std::string toJson(const CalibrationReport& report);

}  // namespace tvac::reports
