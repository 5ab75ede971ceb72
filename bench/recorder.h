#pragma once
/// The run record: one SQLite database per campaign, WAL mode (schema in docs/record.md).
/// Samples are written inside a transaction committed about once a second, so after a kill -9
/// the database opens and holds every sample up to about the last second; runs left 'running'
/// are marked 'interrupted' the next time the database is opened.
///
/// Thread contract: one thread writes (the sequencer's).

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "bench/record_lock.h"
#include "estimator/metrics.h"

struct sqlite3;
struct sqlite3_stmt;

namespace tvac::bench {

/// One payload frame with every other stream put on its time base: the latest reading of each
/// instrument at the frame's arrival, with that reading's own time stamp kept beside it.
struct AlignedSample {
  double t_s = 0.0;  ///< bench time at the frame's arrival
  int segment = 0;
  std::uint32_t payload_seq = 0;
  std::uint64_t payload_t_ms = 0;
  double node_c[4] = {0, 0, 0, 0};
  double heater_w = 0.0;
  std::uint16_t status = 0;
  double reference_c = 0.0, reference_t_s = 0.0;
  double pressure_kpa = 0.0, pressure_t_s = 0.0;
  double air_c = 0.0, air_t_s = 0.0;
  double air_setpoint_c = 0.0, pressure_setpoint_kpa = 0.0;
  double estimate_c = 0.0;
};

enum class RunState { kRunning, kPassed, kFailed, kAborted, kInterrupted, kError };
const char* runStateName(RunState s);

struct RunInfo {
  std::int64_t id = 0;
  int test_index = 0;
  std::string profile;
  std::string state;
  std::string reason;
  std::int64_t samples = 0;
};

class Recorder {
 public:
  /// Opens or creates the database; throws InputError naming the path.
  explicit Recorder(const std::string& path);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  /// The campaign row (created on first use; its file text is kept with it).
  void setCampaign(const std::string& name, const std::string& operator_name,
                   const std::string& payload_serial, const std::string& chamber,
                   const std::string& notes, const std::string& file_text);

  std::int64_t beginRun(int test_index, const std::string& profile_name,
                        const std::string& profile_spec, const std::string& profile_text,
                        const std::string& config_text, const std::string& model_text,
                        const std::string& software_version);
  void sample(std::int64_t run, const AlignedSample& s);
  void event(std::int64_t run, double t_s, const std::string& kind, const std::string& message);
  /// One raw instrument reading at its own time (device: chamber, gauge, reference).
  void reading(std::int64_t run, double t_s, const char* device, const char* quantity,
               double value);
  void metrics(std::int64_t run, const std::string& scope, const std::string& series,
               const estimator::ErrorMetrics& m);
  void endRun(std::int64_t run, RunState state, const std::string& reason);

  /// Commits if a second (real time) has passed since the last commit.
  void commitIfDue();
  void commit();

  std::vector<RunInfo> runs();
  /// Runs marked interrupted when this database was opened.
  int interruptedOnOpen() const { return interrupted_on_open_; }
  sqlite3* handle() { return db_; }

 private:
  void exec(const char* sql);
  void migrate();
  void beginIfNeeded();
  sqlite3_stmt* prepare(const char* sql);
  [[noreturn]] void fail(const std::string& what);
  void checkIsRecord();

  std::string path_;
  std::unique_ptr<RecordLock> lock_;
  sqlite3* db_ = nullptr;
  sqlite3_stmt* insert_sample_ = nullptr;
  sqlite3_stmt* insert_event_ = nullptr;
  sqlite3_stmt* insert_reading_ = nullptr;
  bool in_transaction_ = false;
  std::chrono::steady_clock::time_point last_commit_;
  int interrupted_on_open_ = 0;
};

}  // namespace tvac::bench
