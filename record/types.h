#pragma once
/// The run record as types (docs/record.md): what the writer takes and the reader gives back. No
/// SQL here, nor anywhere outside record/: reports, replay, export and the operator's window
/// work on these.

#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace tvac::record {

/// One payload frame with every other stream put on its time base: the latest reading of each
/// instrument at the frame's arrival, with that reading's own time stamp kept beside it. NaN is
/// "no value" (recorded as NULL).
struct Sample {
  double t_s = 0.0;  ///< bench time at the frame's arrival
  int segment = 0;
  std::uint32_t payload_seq = 0;
  std::uint64_t payload_t_ms = 0;
  double node_c[4] = {0, 0, 0, 0};  ///< T0..T3: the payload's four sensors
  double heater_w = 0.0;
  std::uint16_t status = 0;
  double reference_c = 0.0, reference_t_s = 0.0;
  double pressure_kpa = 0.0, pressure_t_s = 0.0;
  double air_c = 0.0, air_t_s = 0.0;
  double air_setpoint_c = 0.0, pressure_setpoint_kpa = 0.0;
  double estimate_c = 0.0;
  /// The primary estimate's standard deviation where its estimator gives one (the Kalman
  /// family), NaN otherwise.
  double estimate_sd_c = std::numeric_limits<double>::quiet_NaN();
};

/// kInvalid: the run cannot be judged (a real-time run that could not keep up with its clock:
/// "invalid (overload)"); never a pass, never an instrument error.
enum class RunState { kRunning, kPassed, kFailed, kAborted, kInterrupted, kError, kInvalid };
const char* runStateName(RunState s);

/// A run as a list shows it.
struct RunSummary {
  std::int64_t id = 0;
  int test_index = 0;
  std::string profile, profile_spec;
  std::string state;           ///< as readers show it: a 'running' run whose bench died is
                               ///< "interrupted (not closed)"
  std::string recorded_state;  ///< as the file holds it
  std::string reason;
  std::string started_utc, ended_utc;
  std::int64_t samples = 0;
  double first_t_s = 0.0, last_t_s = 0.0;  ///< of its samples (0 without any)
  std::string uuid;                        ///< schema 5 on: the run's identity across benches
};

struct CampaignInfo {
  std::string name, operator_name, payload_serial, chamber, notes;
  std::string file_text;  ///< the campaign file's exact text
  std::string created_utc;
  std::string uuid;  ///< schema 5 on
};

struct Event {
  double t_s = 0.0;
  std::string kind, message;
};

struct Reading {
  double t_s = 0.0;
  std::string device, quantity;
  double value = 0.0;
};

/// An acceptance limit as judged when the run closed.
struct LimitRecord {
  std::string description;    ///< "rmse_c (whole) <= 25"
  std::string metric, scope;  ///< metric name, "whole", "settled" or "segment"
  std::string segment;        ///< for scope "segment"
  std::optional<double> min, max;
  double value = 0.0;
  bool passed = false;
};

/// The metrics the live run computed, by scope ("whole", "settled", "segment:NAME") and series
/// ("raw", "estimate"), each metric by name (estimator/metrics.h's table).
struct MetricsRecord {
  std::string scope, series;
  std::map<std::string, double> values;
};

/// One run in full (what RecordReader::run() was asked for).
struct RunRecord {
  RunSummary run;
  CampaignInfo campaign;
  std::string config_text, model_text, profile_text, software_version;
  /// Schema 7 on: what the run ran with, resolved (campaign::runSettingsToml,
  /// "tvac-run-settings/1"); empty before.
  std::string settings_text;
  std::vector<Sample> samples;
  /// The companion estimators' estimates (schema 4 on), by estimator label: (t_s, estimate_c)
  /// in sample order, one per sample of the run.
  std::map<std::string, std::vector<std::pair<double, double>>> companions;
  std::vector<Reading> readings;
  std::vector<Event> events;
  std::vector<MetricsRecord> metrics;
  bool limits_recorded = false;  ///< schema 3 on: the limits below are as judged at the close
  std::vector<LimitRecord> limits;
  /// Schema 6 on: what the run counted as it closed, by name (docs/record.md, "run_counts"):
  /// payload frames expected, received, missing, lost while the bench lagged; samples the
  /// metrics used; how far the bench lagged.
  std::map<std::string, double> counts;
};

}  // namespace tvac::record
