#pragma once
/// What several of tvac-bench's commands take: the estimator's options (from the settings
/// table, estimator/settings.h), the twin's, the model; and the list of commands.

#include <ostream>

#include "analysis/replay.h"
#include "analysis/suite_tune.h"
#include "apps/cli/cli.h"
#include "estimator/io/model_file.h"
#include "estimator/settings.h"
#include "identify/identify.h"
#include "twin/twin.h"

namespace tvac::apps {

using cli::Command;
using cli::Options;

// The commands, one file each.
Command runCommand();
Command reportCommand();
Command exportCommand();
Command replayCommand();
Command offlineCommand();
Command simulateCommand();
Command identifyCommand();
Command calibrateCommand();
Command tuneCommand();
Command profileCommand();
Command profileShowCommand();
Command missionCommand();
Command modelCommand();
Command modelShowCommand();
Command modelSaveCommand();
Command modelOffsetsCommand();
Command portsCommand();
Command suiteCommand();
Command labCommand();
Command labInitCommand();
Command labSyncCommand();
Command labCheckCommand();
Command labRunsCommand();

/// What a table a command prints may hold at most (profile and mission CSV).
inline constexpr double kMaxRows = 1e6;

/// --model, --estimator, --gain, --init, --settle and every --kf-* of the settings table.
void declareEstimatorOptions(Options& o);
/// The same without --model and --estimator: --gain, --init, --settle and the --kf-* options.
void declareEstimatorTuning(Options& o);
void declareTwinOptions(Options& o);
/// "kalman: node process noise, K^2/s (default 4e-07)".
std::string helpText(const estimator::KalmanSetting& s);

estimator::ModelFile modelFrom(const Options& o);
/// --gain as one value or one per node, each within its range.
Eigen::VectorXd gainFrom(const Options& o);
/// One gain, or one per node of the model.
void checkGainFits(const Options& o, const Eigen::VectorXd& gain, const estimator::ModelFile& m);
/// The suite tune's options (--seeds, --period, --max-evaluations) as `tune --suite` and
/// `calibrate` take them.
void declareSuiteTune(Options& o, const std::string& prefix);
analysis::SuiteTuneOptions suiteTuneFrom(const Options& o, double settle_s);
/// --kf-pressure-exponent with a model that carries its own air law is refused (the law wins).
void checkAirLawFlag(const Options& o, const estimator::ModelFile& m);
analysis::ReplayOptions replayFrom(const Options& o);
/// What declareEstimatorTuning() declared, into r (its estimator's name untouched).
void tuningFrom(const Options& o, analysis::ReplayOptions& r);
twin::TwinConfig twinFrom(const Options& o);

/// The runs named by `first` and by every --`option` DATA (a log, a record, RECORD.db:N); a bad
/// run number is a usage error.
std::vector<estimator::IdentificationRun> runsFrom(const Options& o, std::vector<std::string> first,
                                                   const std::string& option, int nodes);

void describeEstimator(std::ostream& out, const estimator::ModelFile& model,
                       const analysis::ReplayOptions& r);

}  // namespace tvac::apps
