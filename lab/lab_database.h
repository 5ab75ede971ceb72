#pragma once
/// The lab database (docs/lab.md, "Schema"): the records of every bench in one PostgreSQL
/// schema `tvac`, on libpqxx. The schema is append-only: a run's later states are new rows
/// (run_states), so the benches' role needs only INSERT and SELECT. A bench's SQLite record stays
/// the source of truth; sync() copies what the lab lacks, in bulk (COPY), in one transaction per
/// run, so after a lost connection, a killed bench, a resume or a second sync every row is there
/// exactly once (each table's rows are numbered per run; the number is the primary key).
///
/// Thread contract: one LabDatabase per thread.

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "record/types.h"

namespace tvac::record {
class RecordReader;
}
namespace pqxx {
class transaction_base;
}

namespace tvac::lab {

/// 2: run_counts; 3: runs.settings_text; 4: bench roles; 5: samples.estimate_sd_c
inline constexpr int kLabSchema = 5;

/// A PostgreSQL error said with the server's address (password redacted) and user.
class LabDatabaseError : public std::runtime_error {
 public:
  /// refused: the server answered and said no (password, role, database): retrying will not help.
  explicit LabDatabaseError(const std::string& what, bool refused = false)
      : std::runtime_error(what), refused_(refused) {}
  bool refused() const { return refused_; }

 private:
  bool refused_;
};

/// What one sync copied.
struct SyncResult {
  int runs = 0;      ///< runs looked at
  int runs_new = 0;  ///< runs the lab did not have
  std::int64_t samples = 0, readings = 0, events = 0, estimates = 0;
  int states = 0;  ///< run state changes recorded
  double seconds = 0.0;
};

/// A run as `lab runs` lists it.
struct LabRun {
  std::string uuid, bench, campaign, payload_serial, profile, state, reason;
  std::string started_utc, ended_utc;
  int test_index = 0;
  std::int64_t samples = 0;
};

struct RunFilter {
  std::string payload_serial;  ///< empty: any
  std::string since_utc;       ///< ISO 8601 date or time; empty: any
  std::string state;           ///< "passed", "failed", ...; empty: any
  std::string bench;           ///< empty: any
};

class LabDatabase {
 public:
  /// Connects to `url` (postgresql://user@host[:port]/db[?sslmode=...]) with `password` (may be
  /// empty: libpq's own PGPASSWORD or ~/.pgpass then apply). Throws LabDatabaseError naming the
  /// server and user, never the password.
  LabDatabase(const std::string& url, const std::string& password);
  ~LabDatabase();
  LabDatabase(const LabDatabase&) = delete;
  LabDatabase& operator=(const LabDatabase&) = delete;

  /// The address as messages show it.
  const std::string& where() const { return where_; }

  /// What `lab init` is to set up besides the schema.
  struct InitOptions {
    /// Each bench id and the role that writes its rows (empty: benchRoleFor(id)).
    std::vector<std::pair<std::string, std::string>> benches;
    std::vector<std::string> readers;  ///< roles that may only read
    /// Where a bench role created here has its password written (`<dir>/<bench>.toml`, owner
    /// only, database_password merged into what is there); empty: a missing role is an error.
    std::string new_secrets_dir;
  };
  struct BenchGrant {
    std::string bench, role;
    bool created = false;      ///< the role was created here, with a new password
    std::string secrets_file;  ///< where that password is (created only)
  };
  struct InitResult {
    int found = 0;  ///< the schema version found (0: none)
    std::vector<BenchGrant> benches;
  };
  /// Creates or migrates the schema (needs a role that may create it, and for a new bench role
  /// one that may create roles), with row-level security: a bench role may insert only rows of
  /// the benches it is mapped to (tvac.bench_roles), and of their runs; it may read everything
  /// and write neither the schema's version nor the map; a reader may only read.
  InitResult init(const InitOptions& options);

  /// Throws a refused LabDatabaseError if this connection's role may not write bench `bench`'s
  /// rows (naming the role, the bench and the `lab init` that maps them).
  void requireWriter(const std::string& bench);

  /// Copies what the lab lacks of the record at `record_path`, written by bench `bench`.
  /// `progress` (if set) is told each run as it is done.
  SyncResult sync(const std::string& record_path, const std::string& bench,
                  const std::function<void(const std::string&)>& progress = {});

  std::vector<LabRun> runs(const RunFilter& filter);

  /// One run as the lab holds it, in the record's types (reports read it as a local record).
  record::RunRecord run(const std::string& uuid);

  /// Per-table row counts and a checksum of a run's samples as the lab holds them, for checks:
  /// "samples", "readings", "events", "estimates" -> count; checksum = sum over samples of
  /// (n+1) * (t_s + estimate_c) in double precision, NaN and NULL as 0.
  struct RunCounts {
    std::int64_t samples = 0, readings = 0, events = 0, estimates = 0, metrics = 0, limits = 0;
    int states = 0;
    double checksum = 0.0;
    std::string state;  ///< the latest
  };
  std::optional<RunCounts> counts(const std::string& uuid);

 private:
  struct Connection;  // pqxx::connection, kept out of this header
  std::unique_ptr<Connection> conn_;
  /// Where this connection's last sync of each run left off: the lab's row count and the
  /// record's last rowid copied, per table (so a sync during a long run reads only what is new),
  /// the run's state in the lab, whether its metrics are in; `done`: a closed run, all there.
  enum Table { kSamples, kReadings, kEvents, kEstimates };
  struct Mark {
    std::int64_t rows[4] = {0, 0, 0, 0};
    std::int64_t rowid[4] = {0, 0, 0, 0};
    std::string state;
    int states = 0;
    bool metrics = false, done = false;
  };
  std::map<std::string, Mark> marks_;
  void syncRun(const record::RecordReader& reader, const record::CampaignInfo& campaign,
               const record::RunSummary& run, const std::string& bench, SyncResult& res);
  /// A run first seen on this connection: its campaign, model and run rows if the lab lacks
  /// them, and how far the lab's copy goes.
  static Mark firstSync(pqxx::transaction_base& w, const record::RecordReader& reader,
                        const record::CampaignInfo& campaign, const record::RunSummary& run,
                        const std::string& bench, SyncResult& res);
  /// The rows the lab lacks, each table by COPY from where its copy ends.
  static void copyRows(pqxx::transaction_base& w, const record::RecordReader& reader,
                       const record::RunSummary& run, Mark& m, SyncResult& res);
  /// A closed run's metrics, limits and counts.
  static void copyClosing(pqxx::transaction_base& w, const record::RecordReader& reader,
                          const record::RunSummary& run);
  std::string where_, user_;
  std::string writer_checked_;  ///< the bench requireWriter() last let through
};

/// The role a bench writes as unless `lab init --bench ID=ROLE` names another: tvac_bench_ and
/// the id in lower case, with '-' and '.' as '_'.
std::string benchRoleFor(const std::string& bench);

/// A run of the lab database as a record of its own: `url` names the database and the run,
/// postgresql://user@host[:port]/db/run/<uuid>. The run is copied into a new SQLite record in
/// `dir` (its id, UUID, state, metrics and limits as the lab holds them), whose path is returned:
/// reports and the window's review read it as they read a bench's own. InputError for an address
/// without /run/<uuid>.
std::string fetchRun(const std::string& url, const std::string& password, const std::string& dir);

/// True if `text` is a lab database address (postgresql:// or postgres://).
bool isLabAddress(const std::string& text);

/// The same checksum over a run of a local record, to compare with LabDatabase::counts().
double recordChecksum(const std::vector<record::Sample>& samples);

}  // namespace tvac::lab
