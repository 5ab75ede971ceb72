#pragma once
/// The run record's writer: one SQLite database per campaign, WAL mode (schema in docs/record.md).
/// Samples are written inside a transaction committed about once a second, so after a kill -9
/// the database opens and holds every sample up to about the last second; runs left 'running'
/// are marked 'interrupted' the next time the database is opened for writing. One writer per
/// record (RecordLock); a file that is not a record, or a record of a newer schema, is refused.
///
/// Thread contract: one thread writes (the sequencer's).

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "estimator/metrics.h"
#include "record/lock.h"
#include "record/types.h"

struct sqlite3;

namespace tvac::record {

class Statement;

class Recorder {
 public:
  /// Opens or creates the database (migrating an older record); throws InputError naming the
  /// path.
  explicit Recorder(const std::string& path);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  /// The campaign row (created on first use; its file text is kept with it).
  void setCampaign(const std::string& name, const std::string& operator_name,
                   const std::string& payload_serial, const std::string& chamber,
                   const std::string& notes, const std::string& file_text);
  /// A new run in state 'running'; returns its id.
  std::int64_t beginRun(int test_index, const std::string& profile_name,
                        const std::string& profile_spec, const std::string& profile_text,
                        const std::string& config_text, const std::string& model_text,
                        const std::string& software_version, const std::string& settings_text = "");
  /// The run's UUID (schema 5): its identity beyond this record.
  std::string runUuid(std::int64_t run);
  void sample(std::int64_t run, const Sample& s);
  /// A companion estimator's estimate for the sample at t_s (the primary's is in the sample).
  void estimate(std::int64_t run, double t_s, const std::string& estimator, double estimate_c);
  void event(std::int64_t run, double t_s, const std::string& kind, const std::string& message);
  /// One raw instrument reading at its own time (device: chamber, gauge, reference).
  void reading(std::int64_t run, double t_s, const char* device, const char* quantity,
               double value);
  /// Every metric of the table (estimator/metrics.h) of one scope and series.
  void metrics(std::int64_t run, const std::string& scope, const std::string& series,
               const estimator::ErrorMetrics& m);
  /// What the run counted (RunRecord::counts), once as it closes.
  void counts(std::int64_t run, const std::map<std::string, double>& counts);
  /// The acceptance limits as judged at the close.
  void limits(std::int64_t run, const std::vector<LimitRecord>& limits);
  void endRun(std::int64_t run, RunState state, const std::string& reason);

  /// A whole run of another record (a lab database's copy, say) into this one, with its own id,
  /// UUID, state and metrics as they were; the campaign row too if this record has none.
  /// Returns the run's id here.
  std::int64_t importRun(const RunRecord& run);

  /// Commits if a second (real time) has passed since the last commit.
  void commitIfDue();
  void commit();

  /// Every run so far, with its sample count.
  std::vector<RunSummary> runs();
  /// Runs marked interrupted when this database was opened.
  int interruptedOnOpen() const { return interrupted_on_open_; }
  /// The open connection, for tests that check what was written with SQL of their own.
  sqlite3* handle() { return db_; }

 private:
  void exec(const std::string& sql);
  bool hasRunId(std::int64_t id);
  void beginIfNeeded();
  Statement prepare(const std::string& sql, std::string what);

  std::string path_;
  std::unique_ptr<RecordLock> lock_;
  sqlite3* db_ = nullptr;
  std::unique_ptr<Statement> insert_sample_, insert_event_, insert_reading_, insert_estimate_;
  bool in_transaction_ = false;
  std::chrono::steady_clock::time_point last_commit_;
  int interrupted_on_open_ = 0;
};

}  // namespace tvac::record
