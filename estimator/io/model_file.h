#pragma once
/// Thermal model files (TOML, format "tvac-model/1"; docs/formats.md). Every error names the
/// file, line and field.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "estimator/thermal_model.h"

namespace tvac::estimator {

/// What an identification left in the model file ([fit], docs/formats.md): the evidence a
/// reader needs to judge the numbers, kept through a read and a write.
struct FitRecord {
  std::vector<std::string> runs;     ///< fitted on
  std::vector<std::string> holdout;  ///< validated on
  std::string law;                   ///< which air law was chosen, and why
  /// The form identify did not choose, as it was fitted (its floor and exponent): the suite's
  /// tune flies some of its payloads with it, so that the settings do not trust the chosen
  /// form more than the evidence does.
  std::optional<AirLaw> other_law;
  struct Parameter {
    std::string name;  ///< as identify prints it, e.g. "g4 surface (W/K)"
    double prior = 0.0, value = 0.0;
    double sd = 0.0;   ///< NaN when the fit could not tell (written as no sd)
    std::string flag;  ///< "at its bound", "sd larger than its value", or empty
    /// Its row of the fit's correlation matrix over `parameters` (log space for capacities and
    /// conductances); empty when not known. The suite's tune draws correlated payloads with it.
    std::vector<double> correlation = {};
  };
  std::vector<Parameter> parameters;
  struct Node {
    std::string name;
    double fit_rmse_c = 0.0;
    /// Simulation RMSE over the held-out runs with the fitted model and with the prior.
    std::optional<double> holdout_rmse_c, prior_holdout_rmse_c;
    /// The refusal rule: held out, worse than the prior by more than 1 % (a fit at the noise
    /// floor moves the last digit either way).
    bool worseThanPrior() const {
      return holdout_rmse_c && prior_holdout_rmse_c &&
             *holdout_rmse_c > 1.01 * *prior_holdout_rmse_c;
    }
  };
  std::vector<Node> nodes;
};

struct ModelFile {
  std::string name;    ///< [model].name
  std::string source;  ///< [model].source: where the numbers come from
  ThermalModel model;  ///< with its air law when the file has [air_law]
  std::optional<FitRecord> fit;
};

/// Parses model text; `file` names it in messages.
ModelFile parseModelFile(std::string_view text, const std::string& file);

/// Loads a model from a path, or "builtin:NAME" for an embedded model ("builtin:table3").
ModelFile loadModelFile(const std::string& spec);

/// The default model: the paper's Table 3, as embedded at build time.
ModelFile defaultModelFile();

/// Writes a model as TOML that parseModelFile() reads back to the same numbers.
std::string formatModelFile(const ModelFile& file);

/// Writes formatModelFile() to a path; throws InputError when the file cannot be written.
void saveModelFile(const ModelFile& file, const std::string& path);

}  // namespace tvac::estimator
