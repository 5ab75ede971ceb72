#include "analysis/offline.h"

#include <cstdio>
#include <filesystem>

#include "analysis/log_csv.h"
#include "common/input_error.h"
#include "profiles/profile_file.h"
#include "version.h"

namespace tvac::analysis {
namespace {

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string stemOf(const std::string& spec) {
  const auto colon = spec.rfind(':');
  if (spec.starts_with("builtin:") && colon != std::string::npos) return spec.substr(colon + 1);
  return std::filesystem::path(spec).stem().string();
}

}  // namespace

std::size_t simulateToLog(const profiles::Profile& profile, const std::string& profile_source,
                          const estimator::ModelFile& model, const twin::TwinConfig& config,
                          const std::string& log_path) {
  std::string segments;
  for (std::size_t i = 0; i < profile.segments.size(); ++i) {
    if (i) segments += ";";
    segments += std::to_string(i) + "=" + profile.segments[i].name;
  }
  const std::vector<std::pair<std::string, std::string>> meta = {
      {"generator", std::string("tvac-bench ") + kVersion + " simulate (offline payload twin)"},
      {"profile", profile.name},
      {"profile_source", profile_source},
      {"model", model.name},
      {"seed", std::to_string(config.seed)},
      {"mismatch", num(config.mismatch)},
      {"air_pressure_exponent", num(config.air_pressure_exponent)},
      {"sensor_noise_c", num(config.sensor_noise_c)},
      {"sample_period_s", num(config.sample_period_s)},
      {"segments", segments},
      {"units", "s, °C, W, kPa; segment is the profile segment index"},
  };
  LogWriter writer(log_path, meta, model.model.size());
  std::size_t count = 0;
  twin::runTwin(profile, model.model, config, [&](const twin::TwinSample& s) {
    writer.write(s);
    ++count;
  });
  writer.close();
  return count;
}

std::vector<ReplayResult> runOffline(const OfflineOptions& options,
                                     const estimator::ModelFile& model,
                                     const std::function<void(const std::string&)>& progress) {
  std::error_code ec;
  std::filesystem::create_directories(options.out_dir, ec);
  if (ec)
    throw InputError(options.out_dir, 0, "", "cannot create the output folder: " + ec.message());
  // Read every profile first: a bad file stops the campaign before anything runs.
  std::vector<profiles::Profile> loaded;
  for (const auto& spec : options.profiles) {
    loaded.push_back(profiles::loadProfile(spec));
    twin::checkTwinRun(loaded.back(), model.model, options.twin);
  }

  std::vector<ReplayResult> results;
  for (std::size_t i = 0; i < loaded.size(); ++i) {
    const auto stem = stemOf(options.profiles[i]);
    const auto log = (std::filesystem::path(options.out_dir) / (stem + ".csv")).string();
    progress("simulating " + loaded[i].name + " (" + options.profiles[i] + ", " +
             num(loaded[i].nominalDuration_s()) + " s) -> " + log);
    simulateToLog(loaded[i], options.profiles[i], model, options.twin, log);
    ReplayOptions replay = options.replay;
    replay.series_path =
        (std::filesystem::path(options.out_dir) / (stem + "-estimate.csv")).string();
    results.push_back(replayLog(log, model.model, replay));
  }
  return results;
}

}  // namespace tvac::analysis
