#include "lab/lab_database.h"

#include <array>
#include <cctype>
#include <charconv>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <pqxx/pqxx>
#include <tuple>

#include "common/input_error.h"
#include "common/url.h"
#include "lab/secrets.h"
#include "record/reader.h"
#include "record/sample_columns.h"
#include "record/writer.h"

// A double that is NULL when it is NaN ("no value", as the record keeps it), written in the
// shortest form that reads back to the same double.
namespace tvac::lab {
struct Real {
  double v;
};
/// A field of a COPY row as text, or NULL.
struct CopyField {
  std::string text;
  bool null = false;
};
}  // namespace tvac::lab

namespace pqxx {
template <>
struct string_traits<tvac::lab::Real> {
  static constexpr const char* name() noexcept { return "tvac::lab::Real"; }
  static constexpr bool has_null() noexcept { return true; }
  static bool is_null(tvac::lab::Real r) { return std::isnan(r.v); }
  static tvac::lab::Real null() { return {std::numeric_limits<double>::quiet_NaN()}; }
  static void from_string(const char s[], tvac::lab::Real& r) {
    string_traits<double>::from_string(s, r.v);
  }
  static std::string to_string(tvac::lab::Real r) {
    if (std::isinf(r.v)) return r.v > 0 ? "Infinity" : "-Infinity";
    char buf[32];
    const auto res = std::to_chars(buf, buf + sizeof buf, r.v);
    return std::string(buf, res.ptr);
  }
};
template <>
struct string_traits<tvac::lab::CopyField> {
  static constexpr const char* name() noexcept { return "tvac::lab::CopyField"; }
  static constexpr bool has_null() noexcept { return true; }
  static bool is_null(const tvac::lab::CopyField& f) { return f.null; }
  static tvac::lab::CopyField null() { return {"", true}; }
  static void from_string(const char s[], tvac::lab::CopyField& f) { f = {s, false}; }
  static std::string to_string(const tvac::lab::CopyField& f) { return f.text; }
};
}  // namespace pqxx

namespace tvac::lab {
namespace {

constexpr const char* kSchemaTemplate = R"sql(
CREATE SCHEMA IF NOT EXISTS tvac;
CREATE TABLE IF NOT EXISTS tvac.schema_info (
  version integer NOT NULL, applied timestamptz NOT NULL DEFAULT now());
CREATE TABLE IF NOT EXISTS tvac.campaigns (
  uuid uuid PRIMARY KEY, bench text NOT NULL, name text NOT NULL, operator text NOT NULL,
  payload_serial text NOT NULL, chamber text NOT NULL, notes text NOT NULL,
  file_text text NOT NULL, created_utc text NOT NULL, synced timestamptz NOT NULL DEFAULT now());
CREATE TABLE IF NOT EXISTS tvac.models (sha256 text PRIMARY KEY, text text NOT NULL);
CREATE TABLE IF NOT EXISTS tvac.runs (
  uuid uuid PRIMARY KEY, campaign_uuid uuid NOT NULL REFERENCES tvac.campaigns,
  bench text NOT NULL, local_id bigint NOT NULL, test_index integer NOT NULL,
  profile text NOT NULL, profile_spec text NOT NULL, profile_text text, started_utc text NOT NULL,
  config_text text NOT NULL, model_sha256 text NOT NULL REFERENCES tvac.models,
  software_version text NOT NULL, settings_text text);
ALTER TABLE tvac.runs ADD COLUMN IF NOT EXISTS settings_text text;
CREATE TABLE IF NOT EXISTS tvac.run_states (
  run_uuid uuid NOT NULL REFERENCES tvac.runs, position integer NOT NULL, state text NOT NULL,
  reason text NOT NULL, ended_utc text, synced timestamptz NOT NULL DEFAULT now(),
  PRIMARY KEY (run_uuid, position));
@SAMPLES@
CREATE TABLE IF NOT EXISTS tvac.estimates (
  run_uuid uuid NOT NULL REFERENCES tvac.runs, n integer NOT NULL,
  t_s double precision NOT NULL, estimator text NOT NULL, estimate_c double precision,
  PRIMARY KEY (run_uuid, n));
CREATE TABLE IF NOT EXISTS tvac.readings (
  run_uuid uuid NOT NULL REFERENCES tvac.runs, n integer NOT NULL,
  t_s double precision NOT NULL, device text NOT NULL, quantity text NOT NULL,
  value double precision, PRIMARY KEY (run_uuid, n));
CREATE TABLE IF NOT EXISTS tvac.events (
  run_uuid uuid NOT NULL REFERENCES tvac.runs, n integer NOT NULL,
  t_s double precision NOT NULL, kind text NOT NULL, message text NOT NULL,
  PRIMARY KEY (run_uuid, n));
CREATE TABLE IF NOT EXISTS tvac.metric_values (
  run_uuid uuid NOT NULL REFERENCES tvac.runs, scope text NOT NULL, series text NOT NULL,
  metric text NOT NULL, value double precision, PRIMARY KEY (run_uuid, scope, series, metric));
CREATE TABLE IF NOT EXISTS tvac.limits (
  run_uuid uuid NOT NULL REFERENCES tvac.runs, position integer NOT NULL,
  description text NOT NULL, metric text NOT NULL, scope text NOT NULL, segment text,
  min double precision, max double precision, value double precision, passed boolean NOT NULL,
  PRIMARY KEY (run_uuid, position));
CREATE TABLE IF NOT EXISTS tvac.run_counts (
  run_uuid uuid NOT NULL REFERENCES tvac.runs, name text NOT NULL, value double precision,
  PRIMARY KEY (run_uuid, name));
CREATE INDEX IF NOT EXISTS campaigns_by_serial ON tvac.campaigns (payload_serial);
CREATE OR REPLACE VIEW tvac.run_list AS
  SELECT r.uuid, r.bench, c.name AS campaign, c.payload_serial, r.test_index, r.profile,
         r.started_utc, s.state, s.reason, s.ended_utc,
         (SELECT count(*) FROM tvac.samples x WHERE x.run_uuid = r.uuid) AS samples
  FROM tvac.runs r JOIN tvac.campaigns c ON c.uuid = r.campaign_uuid
  LEFT JOIN LATERAL (SELECT state, reason, ended_utc FROM tvac.run_states
                     WHERE run_uuid = r.uuid ORDER BY position DESC LIMIT 1) s ON true;
)sql";

// Who may write what (docs/lab.md, "Security"): each bench role inserts only the rows of the
// benches tvac.bench_roles maps it to, and of those benches' runs; every role of the lab reads
// everything; the schema's owner (and a superuser) is not limited. The tables a sync fills by
// COPY (samples, readings, events, estimates) cannot have row-level security (PostgreSQL
// refuses COPY FROM into such a table), so a statement trigger checks their new rows instead.
constexpr const char* kSecuritySql = R"sql(
CREATE TABLE IF NOT EXISTS tvac.bench_roles (
  role name NOT NULL, bench text NOT NULL, PRIMARY KEY (role, bench));
CREATE OR REPLACE FUNCTION tvac.is_lab_owner() RETURNS boolean LANGUAGE sql STABLE AS $$
  SELECT pg_has_role(current_user, (SELECT nspowner FROM pg_namespace WHERE nspname = 'tvac'),
                     'MEMBER') $$;
CREATE OR REPLACE FUNCTION tvac.may_write_bench(b text) RETURNS boolean LANGUAGE sql STABLE AS $$
  SELECT tvac.is_lab_owner() OR EXISTS (
    SELECT 1 FROM tvac.bench_roles WHERE role = current_user AND bench = b) $$;
CREATE OR REPLACE FUNCTION tvac.may_write_run(r uuid) RETURNS boolean LANGUAGE sql STABLE AS $$
  SELECT tvac.is_lab_owner() OR EXISTS (
    SELECT 1 FROM tvac.runs x JOIN tvac.bench_roles b ON b.bench = x.bench
    WHERE x.uuid = r AND b.role = current_user) $$;
-- The runs first, then the check per run: in one query the planner pushes the check below the
-- DISTINCT and runs it for every row (100,000 samples: 3.2 s instead of 0.02 s).
CREATE OR REPLACE FUNCTION tvac.check_run_rows() RETURNS trigger LANGUAGE plpgsql AS $$
DECLARE r uuid;
BEGIN
  FOR r IN SELECT DISTINCT run_uuid FROM new_rows LOOP
    IF NOT tvac.may_write_run(r) THEN
      RAISE EXCEPTION 'role % may not write rows of another bench''s run into tvac.%',
        current_user, TG_TABLE_NAME USING ERRCODE = '42501';
    END IF;
  END LOOP;
  RETURN NULL;
END $$;
DO $$
DECLARE t text;
BEGIN
  FOREACH t IN ARRAY ARRAY['schema_info', 'bench_roles', 'campaigns', 'models', 'runs',
                           'run_states', 'metric_values', 'limits', 'run_counts'] LOOP
    EXECUTE format('ALTER TABLE tvac.%I ENABLE ROW LEVEL SECURITY', t);
    EXECUTE format('DROP POLICY IF EXISTS lab_read ON tvac.%I', t);
    EXECUTE format('CREATE POLICY lab_read ON tvac.%I FOR SELECT USING (true)', t);
    EXECUTE format('DROP POLICY IF EXISTS own_rows ON tvac.%I', t);
  END LOOP;
  FOREACH t IN ARRAY ARRAY['run_states', 'metric_values', 'limits', 'run_counts'] LOOP
    EXECUTE format('CREATE POLICY own_rows ON tvac.%I FOR INSERT '
                   'WITH CHECK (tvac.may_write_run(run_uuid))', t);
  END LOOP;
  FOREACH t IN ARRAY ARRAY['samples', 'readings', 'events', 'estimates'] LOOP
    EXECUTE format('CREATE OR REPLACE TRIGGER own_rows AFTER INSERT ON tvac.%I REFERENCING '
                   'NEW TABLE AS new_rows FOR EACH STATEMENT EXECUTE FUNCTION '
                   'tvac.check_run_rows()', t);
  END LOOP;
END $$;
CREATE POLICY own_rows ON tvac.campaigns FOR INSERT WITH CHECK (tvac.may_write_bench(bench));
CREATE POLICY own_rows ON tvac.runs FOR INSERT WITH CHECK (
  tvac.may_write_bench(bench) AND EXISTS (
    SELECT 1 FROM tvac.campaigns c WHERE c.uuid = campaign_uuid AND c.bench = runs.bench));
CREATE POLICY own_rows ON tvac.models FOR INSERT WITH CHECK (
  sha256 = encode(sha256(convert_to(text, 'UTF8')), 'hex'));
)sql";

// The tables a bench inserts into (not schema_info nor bench_roles).
constexpr const char* kBenchTables =
    "tvac.campaigns, tvac.models, tvac.runs, tvac.run_states, tvac.samples, tvac.estimates, "
    "tvac.readings, tvac.events, tvac.metric_values, tvac.limits, tvac.run_counts";

// A password for a role created here: 24 hex digits from the kernel's generator.
std::string newPassword() {
  std::ifstream in("/dev/urandom", std::ios::binary);
  unsigned char bytes[12] = {};
  in.read(reinterpret_cast<char*>(bytes), sizeof bytes);
  if (!in) throw std::runtime_error("cannot read /dev/urandom for a new role's password");
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  for (const unsigned char b : bytes) {
    out += kHex[b >> 4];
    out += kHex[b & 15];
  }
  return out;
}

// The lab's schema, its samples table from the record's column table.
const std::string& schemaSql() {
  static const std::string kSql = [] {
    std::string samples =
        "CREATE TABLE IF NOT EXISTS tvac.samples (\n  run_uuid uuid NOT NULL REFERENCES tvac.runs, "
        "n "
        "integer NOT NULL";
    for (const auto& c : record::sampleColumns()) {
      samples += ",\n  " + std::string(c.name) + (c.integer ? " bigint" : " double precision") +
                 (c.required ? " NOT NULL" : "");
    }
    samples += ",\n  PRIMARY KEY (run_uuid, n));";
    // A lab made by an older version: the record's newer sample columns added (NULL before).
    for (const auto& c : record::sampleColumns()) {
      if (c.required) continue;
      samples += "\nALTER TABLE tvac.samples ADD COLUMN IF NOT EXISTS " + std::string(c.name) +
                 (c.integer ? " bigint;" : " double precision;");
    }
    std::string sql = kSchemaTemplate;
    sql.replace(sql.find("@SAMPLES@"), 9, samples);
    return sql;
  }();
  return kSql;
}

// One sample field as the COPY stream writes it: no value, an integer, or a real exactly.
CopyField copyField(const record::SampleColumn& c, double v) {
  if (std::isnan(v)) return {"", true};
  if (c.integer) return {std::to_string(static_cast<long long>(v)), false};
  return {pqxx::string_traits<Real>::to_string(Real{v}), false};
}

// A libpq keyword value, quoted.
std::string keywordValue(const std::string& v) {
  std::string out = "'";
  for (const char ch : v) {
    if (ch == '\'' || ch == '\\') out += '\\';
    out += ch;
  }
  return out + "'";
}

// A parameter for NULLIF($n, '')::double precision: "" for NaN ("no value").
std::string numParam(double v) { return std::isnan(v) ? std::string() : pqxx::to_string(Real{v}); }

std::string text(const pqxx::field& f) { return f.is_null() ? std::string() : f.c_str(); }
double real(const pqxx::field& f) {
  return f.is_null() ? std::numeric_limits<double>::quiet_NaN() : f.as<double>();
}

}  // namespace

struct LabDatabase::Connection : pqxx::connection {
  using pqxx::connection::connection;
};

LabDatabase::LabDatabase(const std::string& url_text, const std::string& password)
    : where_(redactedUrl(url_text)) {
  const auto url = parseUrl(url_text);
  if (!url || (url->scheme != "postgresql" && url->scheme != "postgres")) {
    throw LabDatabaseError("'" + where_ +
                           "' is not a lab database address: use postgresql://user@host[:port]/db");
  }
  if (url->has_password) {
    throw LabDatabaseError("'" + where_ +
                           "': give the password in TVAC_LAB_DATABASE_PASSWORD or the secrets "
                           "file, not in the address (it would show in shell histories and "
                           "process lists)");
  }
  user_ = url->user;
  std::string info = "host=" + keywordValue(url->host);
  if (url->port) info += " port=" + std::to_string(url->port);
  if (!url->path.empty()) info += " dbname=" + keywordValue(url->path);
  if (!user_.empty()) info += " user=" + keywordValue(user_);
  if (!password.empty()) info += " password=" + keywordValue(password);
  info += " connect_timeout=5 application_name='tvac-bench'";
  // ?sslmode=verify-full&sslrootcert=/path: libpq's own keywords.
  std::string q = url->query;
  while (!q.empty()) {
    const auto amp = q.find('&');
    const std::string kv = q.substr(0, amp);
    q = amp == std::string::npos ? "" : q.substr(amp + 1);
    const auto eq = kv.find('=');
    if (eq == std::string::npos) continue;
    const std::string key = kv.substr(0, eq);
    if (key == "password") {
      throw LabDatabaseError("'" + where_ + "': a password does not go in the address");
    }
    info += " " + key + "=" + keywordValue(kv.substr(eq + 1));
  }
  try {
    conn_ = std::make_unique<Connection>(info);
  } catch (const std::exception& e) {
    std::string why = redactedUrl(e.what());
    while (!why.empty() && (why.back() == '\n' || why.back() == ' ')) why.pop_back();
    std::string hint;
    const bool refused = why.find("FATAL") != std::string::npos;
    if (why.find("password authentication failed") != std::string::npos ||
        why.find("no password supplied") != std::string::npos) {
      hint = "; check TVAC_LAB_DATABASE_PASSWORD or the secrets file (docs/lab.md)";
    }
    throw LabDatabaseError("lab database " + where_ + " (host " + url->host + ", user " +
                               (user_.empty() ? std::string("(default)") : user_) + "): " + why +
                               hint,
                           refused);
  }
}

LabDatabase::~LabDatabase() = default;

std::string benchRoleFor(const std::string& bench) {
  std::string role = "tvac_bench_";
  for (const char ch : bench) {
    const auto c = static_cast<unsigned char>(ch);
    role += std::isalnum(c) ? static_cast<char>(std::tolower(c)) : '_';
  }
  return role;
}

LabDatabase::InitResult LabDatabase::init(const InitOptions& options) {
  pqxx::work w(*conn_);
  InitResult result;
  const auto exists = w.exec(
      "SELECT 1 FROM information_schema.tables WHERE table_schema = 'tvac' AND table_name = "
      "'schema_info'");
  if (!exists.empty()) {
    const auto v = w.exec("SELECT max(version) FROM tvac.schema_info");
    if (!v.empty() && !v[0][0].is_null()) result.found = v[0][0].as<int>();
  }
  if (result.found > kLabSchema) {
    throw LabDatabaseError("lab database " + where_ + " has schema " +
                           std::to_string(result.found) + ", newer than this version's " +
                           std::to_string(kLabSchema));
  }
  w.exec(schemaSql());
  w.exec(kSecuritySql);
  if (result.found < kLabSchema)
    w.exec("INSERT INTO tvac.schema_info (version) VALUES (" + std::to_string(kLabSchema) + ")");
  auto roleExists = [&](const std::string& role) {
    return !w.exec_params("SELECT 1 FROM pg_roles WHERE rolname = $1", role).empty();
  };
  for (const auto& reader : options.readers) {
    if (!roleExists(reader)) {
      throw LabDatabaseError("lab database " + where_ + ": no role '" + reader +
                             "' to let read (CREATE ROLE " + reader + " LOGIN PASSWORD ...)");
    }
    const std::string role = w.quote_name(reader);
    w.exec("GRANT USAGE ON SCHEMA tvac TO " + role);
    // Schema 3 and before granted INSERT on every table: a reader only reads.
    w.exec("REVOKE INSERT, UPDATE, DELETE, TRUNCATE ON ALL TABLES IN SCHEMA tvac FROM " + role);
    w.exec("GRANT SELECT ON ALL TABLES IN SCHEMA tvac TO " + role);
  }
  for (const auto& [bench, given_role] : options.benches) {
    BenchGrant g{bench, given_role.empty() ? benchRoleFor(bench) : given_role, false, ""};
    if (g.role.size() > 63) {
      throw LabDatabaseError("bench '" + bench + "': its role name '" + g.role +
                             "' is longer than PostgreSQL's 63 bytes; name one: --bench " + bench +
                             "=ROLE");
    }
    const std::string role = w.quote_name(g.role);
    if (!roleExists(g.role)) {
      if (options.new_secrets_dir.empty()) {
        throw LabDatabaseError("lab database " + where_ + ": no role '" + g.role + "' for bench '" +
                               bench + "'; give --new-secrets DIR to create it with a new " +
                               "password written to DIR/" + bench + ".toml, or create it yourself");
      }
      const std::string password = newPassword();
      w.exec("CREATE ROLE " + role + " LOGIN PASSWORD " + w.quote(password));
      g.created = true;
      g.secrets_file =
          (std::filesystem::path(options.new_secrets_dir) / (bench + ".toml")).string();
      writeSecret(g.secrets_file, "database_password", password);
    }
    w.exec("GRANT USAGE ON SCHEMA tvac TO " + role);
    // Schema 3 and before granted INSERT on every table, the version's and the map's included.
    w.exec("REVOKE INSERT, UPDATE, DELETE, TRUNCATE ON ALL TABLES IN SCHEMA tvac FROM " + role);
    w.exec("GRANT SELECT ON ALL TABLES IN SCHEMA tvac TO " + role);
    w.exec(std::string("GRANT INSERT ON ") + kBenchTables + " TO " + role);
    w.exec_params(
        "INSERT INTO tvac.bench_roles (role, bench) VALUES ($1, $2) ON CONFLICT DO NOTHING", g.role,
        bench);
    result.benches.push_back(std::move(g));
  }
  w.commit();
  return result;
}

void LabDatabase::requireWriter(const std::string& bench) {
  if (writer_checked_ == bench) return;
  pqxx::work w(*conn_);
  bool may = false;
  try {
    may = w.exec_params("SELECT tvac.may_write_bench($1)", bench)[0][0].as<bool>();
  } catch (const pqxx::sql_error& e) {
    throw LabDatabaseError("lab database " + where_ + " has no bench roles (schema " +
                               std::to_string(kLabSchema) +
                               "): run tvac-bench lab init as its owner (docs/lab.md)",
                           true);
  }
  if (!may) {
    const std::string who = user_.empty() ? std::string("this role") : "role '" + user_ + "'";
    throw LabDatabaseError(
        "lab database " + where_ + ": " + who + " may not write bench '" + bench +
            "''s rows; its owner maps them with: tvac-bench lab init URL " + "--bench " + bench +
            (user_.empty() ? "" : "=" + user_) + " (docs/lab.md, Security)",
        true);
  }
  writer_checked_ = bench;
}

SyncResult LabDatabase::sync(const std::string& record_path, const std::string& bench,
                             const std::function<void(const std::string&)>& progress) {
  const auto start = std::chrono::steady_clock::now();
  SyncResult res;
  requireWriter(bench);
  const record::RecordReader reader(record_path);
  const auto campaign = reader.campaign();
  if (campaign.uuid.empty()) {
    throw LabDatabaseError(record_path + ": this record has no campaign yet (nothing to sync)");
  }
  // Without the samples' counts: those read every sample, and the marks make them unneeded.
  for (const auto& run : reader.runs(false)) {
    ++res.runs;
    auto known = marks_.find(run.uuid);
    if (known != marks_.end() && known->second.done) continue;  // closed and all there
    try {
      syncRun(reader, campaign, run, bench, res);
    } catch (...) {
      marks_.erase(run.uuid);  // the next sync counts again what the lab holds
      throw;
    }
    if (progress) {
      progress("run " + std::to_string(run.id) + " (" + run.uuid + "): " + run.recorded_state);
    }
  }
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return res;
}

LabDatabase::Mark LabDatabase::firstSync(pqxx::transaction_base& w,
                                         const record::RecordReader& reader,
                                         const record::CampaignInfo& campaign,
                                         const record::RunSummary& run, const std::string& bench,
                                         SyncResult& res) {
  w.exec_params(
      "INSERT INTO campaigns (uuid, bench, name, operator, payload_serial, chamber, notes, "
      "file_text, created_utc) VALUES ($1,$2,$3,$4,$5,$6,$7,$8,$9) ON CONFLICT DO NOTHING",
      campaign.uuid, bench, campaign.name, campaign.operator_name, campaign.payload_serial,
      campaign.chamber, campaign.notes, campaign.file_text, campaign.created_utc);
  const auto head = reader.run(run.id, record::RecordReader::header());
  w.exec_params(
      "INSERT INTO models (sha256, text) VALUES (encode(sha256(convert_to($1, 'UTF8')), "
      "'hex'), $1) ON CONFLICT DO NOTHING",
      head.model_text);
  const auto inserted = w.exec_params(
      "INSERT INTO runs (uuid, campaign_uuid, bench, local_id, test_index, profile, "
      "profile_spec, profile_text, started_utc, config_text, model_sha256, software_version, "
      "settings_text) VALUES ($1,$2,$3,$4,$5,$6,$7,$8,$9,$10,encode(sha256(convert_to($11, "
      "'UTF8')), 'hex'),$12,$13) ON CONFLICT DO NOTHING",
      run.uuid, campaign.uuid, bench, run.id, run.test_index, run.profile, run.profile_spec,
      head.profile_text, run.started_utc, head.config_text, head.model_text, head.software_version,
      head.settings_text);
  if (inserted.affected_rows() > 0) ++res.runs_new;
  const auto have = w.exec_params(
      "SELECT (SELECT count(*) FROM samples WHERE run_uuid = $1), (SELECT count(*) FROM "
      "readings WHERE run_uuid = $1), (SELECT count(*) FROM events WHERE run_uuid = $1), "
      "(SELECT count(*) FROM estimates WHERE run_uuid = $1), (SELECT count(*) FROM run_states "
      "WHERE run_uuid = $1), (SELECT state FROM run_states WHERE run_uuid = $1 ORDER BY "
      "position DESC LIMIT 1), (SELECT count(*) FROM metric_values WHERE run_uuid = $1)",
      run.uuid)[0];
  Mark m;
  for (int k = 0; k < 4; ++k) m.rows[k] = have[k].as<std::int64_t>();
  m.states = have[4].as<int>();
  m.state = text(have[5]);
  m.metrics = have[6].as<std::int64_t>() > 0;
  return m;
}

void LabDatabase::copyRows(pqxx::transaction_base& w, const record::RecordReader& reader,
                           const record::RunSummary& run, Mark& m, SyncResult& res) {
  // From where the lab's copy ends: the k-th row the first time, after the last row copied since.
  auto from = [&](int k) {
    return m.rowid[k] > 0 ? record::RecordReader::RowsFrom{0, m.rowid[k]}
                          : record::RecordReader::RowsFrom{m.rows[k], 0};
  };
  {
    // The record's sample columns, as the column table lists them (record/sample_columns.h).
    std::vector<std::string> columns{"run_uuid", "n"};
    for (const auto& c : record::sampleColumns()) columns.emplace_back(c.name);
    pqxx::stream_to out(w, "samples", columns);
    std::int64_t& n = m.rows[kSamples];
    const std::int64_t before = n;
    std::array<CopyField, 2 + record::kSampleColumns.size()> row;
    m.rowid[kSamples] = reader.forEachSample(
        run.id,
        [&](const record::Sample& s) {
          row[0] = {run.uuid, false};
          row[1] = {std::to_string(n++), false};
          for (std::size_t c = 0; c < record::kSampleColumns.size(); ++c)
            row[2 + c] = copyField(record::kSampleColumns[c], record::kSampleColumns[c].get(s));
          out << row;
        },
        from(kSamples));
    out.complete();
    res.samples += n - before;
  }
  {
    pqxx::stream_to out(
        w, "readings",
        std::vector<std::string>{"run_uuid", "n", "t_s", "device", "quantity", "value"});
    std::int64_t& n = m.rows[kReadings];
    const std::int64_t before = n;
    m.rowid[kReadings] =
        reader.forEachReading(run.id, from(kReadings), [&](const record::Reading& x) {
          out << std::make_tuple(run.uuid, n++, Real{x.t_s}, x.device, x.quantity, Real{x.value});
        });
    out.complete();
    res.readings += n - before;
  }
  {
    pqxx::stream_to out(w, "events",
                        std::vector<std::string>{"run_uuid", "n", "t_s", "kind", "message"});
    std::int64_t& n = m.rows[kEvents];
    const std::int64_t before = n;
    m.rowid[kEvents] = reader.forEachEvent(run.id, from(kEvents), [&](const record::Event& e) {
      out << std::make_tuple(run.uuid, n++, Real{e.t_s}, e.kind, e.message);
    });
    out.complete();
    res.events += n - before;
  }
  {
    pqxx::stream_to out(
        w, "estimates",
        std::vector<std::string>{"run_uuid", "n", "t_s", "estimator", "estimate_c"});
    std::int64_t& n = m.rows[kEstimates];
    const std::int64_t before = n;
    m.rowid[kEstimates] = reader.forEachEstimate(
        run.id, from(kEstimates), [&](const record::RecordReader::EstimateRow& e) {
          out << std::make_tuple(run.uuid, n++, Real{e.t_s}, e.estimator, Real{e.estimate_c});
        });
    out.complete();
    res.estimates += n - before;
  }
}

void LabDatabase::copyClosing(pqxx::transaction_base& w, const record::RecordReader& reader,
                              const record::RunSummary& run) {
  const auto rec = reader.run(run.id, record::RunParts{false, false, false, true, true});
  for (const auto& metrics : rec.metrics) {
    for (const auto& [metric, value] : metrics.values) {
      w.exec_params(
          "INSERT INTO metric_values (run_uuid, scope, series, metric, value) VALUES "
          "($1,$2,$3,$4,NULLIF($5, '')::double precision)",
          run.uuid, metrics.scope, metrics.series, metric, numParam(value));
    }
  }
  int position = 0;
  for (const auto& l : rec.limits) {
    w.exec_params(
        "INSERT INTO limits (run_uuid, position, description, metric, scope, segment, min, "
        "max, value, passed) VALUES ($1,$2,$3,$4,$5,$6,NULLIF($7, '')::double precision,"
        "NULLIF($8, '')::double precision,NULLIF($9, '')::double precision,$10)",
        run.uuid, position++, l.description, l.metric, l.scope, l.segment,
        l.min ? numParam(*l.min) : std::string(), l.max ? numParam(*l.max) : std::string(),
        numParam(l.value), l.passed);
  }
  for (const auto& [name, value] : rec.counts) {
    w.exec_params(
        "INSERT INTO run_counts (run_uuid, name, value) VALUES ($1,$2,NULLIF($3, '')::double "
        "precision)",
        run.uuid, name, numParam(value));
  }
}

void LabDatabase::syncRun(const record::RecordReader& reader, const record::CampaignInfo& campaign,
                          const record::RunSummary& run, const std::string& bench,
                          SyncResult& res) {
  pqxx::work w(*conn_);
  w.exec("SET LOCAL search_path TO tvac");
  auto it = marks_.find(run.uuid);
  if (it == marks_.end())
    it = marks_.emplace(run.uuid, firstSync(w, reader, campaign, run, bench, res)).first;
  Mark m = it->second;  // written back only once the transaction commits
  copyRows(w, reader, run, m, res);
  if (run.recorded_state != m.state) {
    w.exec_params(
        "INSERT INTO run_states (run_uuid, position, state, reason, ended_utc) VALUES "
        "($1,$2,$3,$4,NULLIF($5, ''))",
        run.uuid, m.states++, run.recorded_state, run.reason, run.ended_utc);
    m.state = run.recorded_state;
    ++res.states;
  }
  // A closed run's metrics and limits, once.
  const bool closed = run.recorded_state != "running";
  if (closed && !m.metrics) {
    copyClosing(w, reader, run);
    m.metrics = true;
  }
  w.commit();
  // An interrupted run may still be resumed into (its bench reopens the record), so only a run
  // with a verdict is done for good.
  m.done = closed && m.metrics && run.recorded_state != "interrupted";
  it->second = m;
}

std::vector<LabRun> LabDatabase::runs(const RunFilter& f) {
  pqxx::work w(*conn_);
  const auto rows = w.exec_params(
      "SELECT uuid, bench, campaign, payload_serial, profile, coalesce(state, ''), "
      "coalesce(reason, ''), started_utc, coalesce(ended_utc, ''), test_index, samples FROM "
      "tvac.run_list WHERE ($1 = '' OR payload_serial = $1) AND ($2 = '' OR started_utc >= $2) "
      "AND ($3 = '' OR state = $3) AND ($4 = '' OR bench = $4) ORDER BY started_utc, bench, "
      "test_index",
      f.payload_serial, f.since_utc, f.state, f.bench);
  std::vector<LabRun> out;
  for (const auto& r : rows) {
    LabRun x;
    x.uuid = text(r[0]);
    x.bench = text(r[1]);
    x.campaign = text(r[2]);
    x.payload_serial = text(r[3]);
    x.profile = text(r[4]);
    x.state = text(r[5]);
    x.reason = text(r[6]);
    x.started_utc = text(r[7]);
    x.ended_utc = text(r[8]);
    x.test_index = r[9].as<int>();
    x.samples = r[10].as<std::int64_t>();
    out.push_back(std::move(x));
  }
  return out;
}

std::optional<LabDatabase::RunCounts> LabDatabase::counts(const std::string& uuid) {
  pqxx::work w(*conn_);
  const auto rows = w.exec_params(
      "SELECT (SELECT count(*) FROM tvac.samples WHERE run_uuid = $1), (SELECT count(*) FROM "
      "tvac.readings WHERE run_uuid = $1), (SELECT count(*) FROM tvac.events WHERE run_uuid = "
      "$1), (SELECT count(*) FROM tvac.estimates WHERE run_uuid = $1), (SELECT count(*) FROM "
      "tvac.metric_values WHERE run_uuid = $1), (SELECT count(*) FROM tvac.limits WHERE "
      "run_uuid = $1), (SELECT count(*) FROM tvac.run_states WHERE run_uuid = $1), (SELECT "
      "coalesce(sum((n + 1) * (coalesce(t_s, 0) + coalesce(estimate_c, 0))), 0) FROM "
      "tvac.samples WHERE run_uuid = $1), (SELECT state FROM tvac.run_states WHERE run_uuid = $1 "
      "ORDER BY position DESC LIMIT 1), EXISTS (SELECT 1 FROM tvac.runs WHERE uuid = $1)",
      uuid);
  const auto r = rows[0];
  if (!r[9].as<bool>()) return std::nullopt;
  RunCounts c;
  c.samples = r[0].as<std::int64_t>();
  c.readings = r[1].as<std::int64_t>();
  c.events = r[2].as<std::int64_t>();
  c.estimates = r[3].as<std::int64_t>();
  c.metrics = r[4].as<std::int64_t>();
  c.limits = r[5].as<std::int64_t>();
  c.states = r[6].as<int>();
  c.checksum = r[7].as<double>();
  c.state = text(r[8]);
  return c;
}

record::RunRecord LabDatabase::run(const std::string& uuid) {
  pqxx::work w(*conn_);
  w.exec("SET LOCAL search_path TO tvac");
  const auto head = w.exec_params(
      "SELECT r.local_id, r.test_index, r.profile, r.profile_spec, r.started_utc, r.config_text, "
      "m.text, r.software_version, r.profile_text, c.name, c.operator, c.payload_serial, "
      "c.chamber, c.notes, c.file_text, c.created_utc, c.uuid, l.state, l.reason, l.ended_utc, "
      "coalesce(r.settings_text, '') FROM runs r JOIN campaigns c ON c.uuid = r.campaign_uuid JOIN "
      "models m ON m.sha256 = "
      "r.model_sha256 JOIN run_list l ON l.uuid = r.uuid WHERE r.uuid::text = $1",
      uuid);
  if (head.empty()) {
    throw LabDatabaseError("lab database " + where_ + ": no run " + uuid +
                           " (tvac-bench lab runs lists them)");
  }
  record::RunRecord r;
  const auto h = head[0];
  r.run.id = h[0].as<std::int64_t>();
  r.run.test_index = h[1].as<int>();
  r.run.profile = text(h[2]);
  r.run.profile_spec = text(h[3]);
  r.run.started_utc = text(h[4]);
  r.config_text = text(h[5]);
  r.model_text = text(h[6]);
  r.software_version = text(h[7]);
  r.profile_text = text(h[8]);
  r.campaign.name = text(h[9]);
  r.campaign.operator_name = text(h[10]);
  r.campaign.payload_serial = text(h[11]);
  r.campaign.chamber = text(h[12]);
  r.campaign.notes = text(h[13]);
  r.campaign.file_text = text(h[14]);
  r.campaign.created_utc = text(h[15]);
  r.campaign.uuid = text(h[16]);
  r.settings_text = text(h[20]);
  r.run.state = r.run.recorded_state = text(h[17]);
  r.run.reason = text(h[18]);
  r.run.ended_utc = text(h[19]);
  r.run.uuid = uuid;
  const auto& columns = record::sampleColumns();
  for (const auto& x : w.exec_params("SELECT " + record::sampleColumnList() +
                                         " FROM samples WHERE run_uuid::text = $1 "
                                         "ORDER BY n",
                                     uuid)) {
    record::Sample s;
    for (std::size_t c = 0; c < columns.size(); ++c)
      columns[c].set(s, real(x[static_cast<int>(c)]));
    r.samples.push_back(s);
  }
  r.run.samples = static_cast<std::int64_t>(r.samples.size());
  if (!r.samples.empty()) {
    r.run.first_t_s = r.samples.front().t_s;
    r.run.last_t_s = r.samples.back().t_s;
  }
  for (const auto& x : w.exec_params(
           "SELECT estimator, t_s, estimate_c FROM estimates WHERE run_uuid::text = $1 ORDER BY n",
           uuid)) {
    r.companions[text(x[0])].emplace_back(real(x[1]), real(x[2]));
  }
  for (const auto& x : w.exec_params(
           "SELECT t_s, device, quantity, value FROM readings WHERE run_uuid::text = $1 ORDER BY n",
           uuid)) {
    r.readings.push_back({real(x[0]), text(x[1]), text(x[2]), real(x[3])});
  }
  for (const auto& x : w.exec_params(
           "SELECT t_s, kind, message FROM events WHERE run_uuid::text = $1 ORDER BY n", uuid)) {
    r.events.push_back({real(x[0]), text(x[1]), text(x[2])});
  }
  for (const auto& x : w.exec_params(
           "SELECT scope, series, metric, value FROM metric_values WHERE run_uuid::text = $1 "
           "ORDER BY scope, series, metric",
           uuid)) {
    const std::string scope = text(x[0]), series = text(x[1]);
    record::MetricsRecord* m = nullptr;
    for (auto& have : r.metrics) {
      if (have.scope == scope && have.series == series) m = &have;
    }
    if (!m) {
      r.metrics.push_back({scope, series, {}});
      m = &r.metrics.back();
    }
    m->values[text(x[2])] = real(x[3]);
  }
  for (const auto& x : w.exec_params(
           "SELECT description, metric, scope, segment, min, max, value, passed FROM limits "
           "WHERE run_uuid::text = $1 ORDER BY position",
           uuid)) {
    record::LimitRecord l;
    l.description = text(x[0]);
    l.metric = text(x[1]);
    l.scope = text(x[2]);
    l.segment = text(x[3]);
    if (!x[4].is_null()) l.min = x[4].as<double>();
    if (!x[5].is_null()) l.max = x[5].as<double>();
    l.value = real(x[6]);
    l.passed = x[7].as<bool>();
    r.limits.push_back(l);
  }
  for (const auto& x : w.exec_params(
           "SELECT name, value FROM run_counts WHERE run_uuid::text = $1 ORDER BY name", uuid)) {
    r.counts[text(x[0])] = real(x[1]);
  }
  r.limits_recorded = r.run.recorded_state != "running" && r.run.recorded_state != "interrupted" &&
                      !r.run.recorded_state.empty();
  return r;
}

bool isLabAddress(const std::string& text) {
  return text.starts_with("postgresql://") || text.starts_with("postgres://");
}

std::string fetchRun(const std::string& url, const std::string& password, const std::string& dir) {
  const auto at = url.rfind("/run/");
  const std::string uuid = at == std::string::npos ? std::string() : url.substr(at + 5);
  if (uuid.size() != 36) {
    throw InputError(redactedUrl(url), 0, "",
                     "a run in the lab database is postgresql://user@host/db/run/<uuid> "
                     "(tvac-bench lab runs lists them)");
  }
  LabDatabase db(url.substr(0, at), password);
  const auto run = db.run(uuid);
  std::filesystem::create_directories(dir);
  const std::string path = (std::filesystem::path(dir) / ("lab-run-" + uuid + ".db")).string();
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path + suffix);
  {
    record::Recorder rec(path);
    rec.importRun(run);
  }
  return path;
}

double recordChecksum(const std::vector<record::Sample>& samples) {
  double sum = 0.0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const double t = std::isnan(samples[i].t_s) ? 0.0 : samples[i].t_s;
    const double e = std::isnan(samples[i].estimate_c) ? 0.0 : samples[i].estimate_c;
    sum += static_cast<double>(i + 1) * (t + e);
  }
  return sum;
}

}  // namespace tvac::lab
