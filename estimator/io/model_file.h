#pragma once
/// Thermal model files (TOML, format "tvac-model/1"; docs/formats.md). Every error names the
/// file, line and field.

#include <string>
#include <string_view>

#include "estimator/thermal_model.h"

namespace tvac::estimator {

struct ModelFile {
  std::string name;    ///< [model].name
  std::string source;  ///< [model].source: where the numbers come from
  ThermalModel model;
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
