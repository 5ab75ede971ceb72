#include "apps/lab_link.h"

#include <unistd.h>

#include <cctype>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <mutex>
#include <thread>

#include "common/input_error.h"
#include "common/url.h"
#include "lab/lab_database.h"
#include "lab/payloads.h"
#include "lab/secrets.h"
#include "lab/telemetry.h"

namespace tvac::apps {
namespace {}  // namespace

std::string defaultBenchId() {
  char buf[256] = {};
  if (gethostname(buf, sizeof buf - 1) != 0 || buf[0] == '\0') return "bench";
  std::string out;
  for (const char ch : std::string(buf)) {
    const bool ok =
        std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_' || ch == '.';
    out += ok ? ch : '_';
  }
  return out;
}

namespace {

/// The record's copy in the lab database, kept up by a thread of its own: every 2 s while the run
/// goes on, once more at the end. A lost database is said once (a notice for the record) and
/// again when it is back, with what was copied then.
class LabSync {
 public:
  LabSync(std::string url, std::string password, std::string record, std::string bench)
      : url_(std::move(url)),
        password_(std::move(password)),
        record_(std::move(record)),
        bench_(std::move(bench)) {
    // A refused password is an error now; an unreachable server is tried again later.
    try {
      db_ = std::make_unique<lab::LabDatabase>(url_, password_);
      db_->requireWriter(bench_);  // a role mapped to another bench: refused now
    } catch (const lab::LabDatabaseError& e) {
      if (e.refused()) throw InputError("[lab] database", 0, "", e.what());
      note(std::string(e.what()) + "; the record keeps everything, the sync catches up");
      down_ = true;
    }
    reached_at_start_ = !down_;
    thread_ = std::thread([this] { loop(); });
  }

  /// Whether the database answered when the sync began (set before its thread starts).
  bool reachedAtStart() const { return reached_at_start_; }

  ~LabSync() { finish(); }

  /// The last sync, then the thread ends (takeNotices() still tells what happened).
  void finish() {
    if (!thread_.joinable()) return;
    {
      std::lock_guard lock(mu_);
      stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }

  std::vector<std::string> takeNotices() {
    std::lock_guard lock(mu_);
    std::vector<std::string> out;
    out.swap(notices_);
    return out;
  }

 private:
  void note(const std::string& line) {
    std::lock_guard lock(mu_);
    notices_.push_back(line);
  }

  void once() {
    // The record is created once the instruments have accepted the run: nothing to copy before.
    if (!std::filesystem::exists(record_)) return;
    try {
      if (!db_) db_ = std::make_unique<lab::LabDatabase>(url_, password_);
      const auto r = db_->sync(record_, bench_);
      if (down_) {
        note("lab database " + redactedUrl(url_) + " back; copied " + std::to_string(r.samples) +
             " sample(s), " + std::to_string(r.events) + " event(s)");
        down_ = false;
      }
    } catch (const std::exception& e) {
      db_.reset();
      if (!down_) {
        note("lab database " + redactedUrl(url_) + " lost: " + redactedUrl(e.what()) +
             "; the record keeps everything, the sync catches up");
      }
      down_ = true;
    }
  }

  void loop() {
    std::unique_lock lock(mu_);
    for (;;) {
      cv_.wait_for(lock, std::chrono::seconds(2), [&] { return stop_; });
      // A stop that came while a sync was under way still gets a sync of its own after it: the
      // run's close may have been written after that sync read the record (a fast run's last
      // test was left "running" in the lab).
      const bool last = stop_;
      lock.unlock();
      once();
      lock.lock();
      if (last) return;
    }
  }

  std::string url_, password_, record_, bench_;
  std::unique_ptr<lab::LabDatabase> db_;
  bool down_ = false;  // the sync thread's, and the constructor's before it starts
  bool reached_at_start_ = false;
  std::mutex mu_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::vector<std::string> notices_;
  std::thread thread_;
};

class LabLink : public bench::RunObserver {
 public:
  LabLink(const campaign::LabSettings& lab, const campaign::Campaign& c, const std::string& db,
          std::ostream& out)
      : out_(out),
        campaign_(c.name),
        serial_(c.payload_serial),
        test_count_(static_cast<int>(c.tests.size())) {
    const auto secrets = lab::loadSecrets(lab.secrets);
    // The database first: a role refused there stops the run before the broker has been told
    // anything (no retained status of a bench that never started).
    if (!lab.database.empty())
      sync_ = std::make_unique<LabSync>(lab.database, secrets.database_password, db, lab.bench);
    if (!lab.broker.empty()) {
      lab::TelemetryOptions o;
      o.broker = lab.broker;
      o.bench = lab.bench;
      o.password = secrets.mqtt_password;
      o.ca_file = lab.ca_file;
      telemetry_ = std::make_unique<lab::Telemetry>(o);
      if (const auto problem = telemetry_->waitConnected(std::chrono::seconds(3))) {
        if (problem->refused) throw InputError("[lab] broker", 0, "", problem->message);
        out << "warning: " << problem->message << "\n";
      } else {
        out << "lab: telemetry on " << lab::brokerText(o) << " as " << telemetry_->topicRoot()
            << "\n";
      }
      telemetry_->takeNotices();  // said above
      publishStatus("idle");
    }
    if (sync_) {
      for (const auto& n : sync_->takeNotices()) out << "warning: " << n << "\n";
      // Issue #29: "synced" right after "connection refused" said what had not happened.
      if (sync_->reachedAtStart())
        out << "lab: record copied to " << redactedUrl(lab.database)
            << " every 2 s and at the end\n";
      else
        out << "lab: record to be synced to " << redactedUrl(lab.database)
            << " once it answers (tried again every 2 s)\n";
    }
  }

  ~LabLink() override {
    // The last sync, after the record's close; what happened after the last tick is said here,
    // since no run records it any more.
    std::vector<std::string> late;
    if (sync_) {
      sync_->finish();
      late = sync_->takeNotices();
    }
    if (telemetry_) {
      for (auto& n : telemetry_->takeNotices()) late.push_back(std::move(n));
    }
    telemetry_.reset();
    for (const auto& n : late) out_ << "lab: " << n << "\n";
  }

  void runStarted(const RunStart& s) override {
    run_ = s;
    tests_done_ = s.test_index;  // the tests before it have their verdicts (also on a resume)
    segment_.clear();
    state_ = "running";
    last_progress_ = {};
    publishStatus("running");
  }

  void sample(const bench::AlignedSample& x,
              const std::vector<std::pair<std::string, double>>& companions) override {
    if (!telemetry_) return;
    const auto at = static_cast<std::size_t>(x.segment);
    telemetry_->sample(run_.run_uuid,
                       lab::sampleJson(x, at < run_.segments.size() ? run_.segments[at] : "",
                                       run_.primary_label, companions));
  }

  void progress(const bench::Progress& p) override {
    if (!telemetry_) return;
    const std::string state = p.state == "paused" ? "paused" : "running";
    if (p.segment_name != segment_ || state != state_) {
      segment_ = p.segment_name;
      state_ = state;
      publishStatus(state_);
    }
    const auto now = std::chrono::steady_clock::now();
    if (now - last_progress_ < std::chrono::seconds(1)) return;
    last_progress_ = now;
    lab::ProgressInfo info;
    info.test_index = p.test_index;
    info.test = p.test_name;
    info.segment = p.segment_name;
    info.state = p.state;
    info.elapsed_s = p.elapsed_s;
    info.remaining_s = p.remaining_s;
    info.reference_c = p.reference_c;
    info.estimate_c = p.estimate_c;
    info.rmse_c = p.rmse_c;
    info.samples = p.samples;
    telemetry_->progress(run_.run_uuid, lab::progressJson(info));
  }

  void event(const bench::RunEvent& e) override {
    if (telemetry_) {
      telemetry_->event(run_.run_uuid, lab::eventJson(e.test_index, e.t_s, e.kind, e.message));
    }
  }

  void runEnded(const bench::TestOutcome& o) override {
    if (!telemetry_) return;
    lab::VerdictInfo v;
    v.run_uuid = run_.run_uuid;
    v.test_index = run_.test_index;
    v.test = run_.test_name;
    v.state = bench::runStateName(o.state);
    v.reason = o.reason;
    v.samples = o.samples;
    v.rmse_c = o.estimate.whole.rmse_c;
    v.settled_rmse_c = o.estimate.settled.rmse_c;
    for (const auto& l : o.limits) v.limits.push_back({l.limit.describe(), l.value, l.passed});
    telemetry_->verdict(run_.run_uuid, lab::verdictJson(v));
    ++tests_done_;
    // Between tests the bench runs none: idle says no test, segment or run (the verdict topic
    // keeps the last one).
    const bool aborted = o.state == bench::RunState::kAborted;
    if (!aborted) run_ = RunStart{};
    publishStatus(aborted ? "aborted" : "idle");
  }

  void campaignEnded(const std::string& verdict, int ran, int passed) override {
    if (!telemetry_) return;
    run_ = RunStart{};
    campaign_verdict_ = verdict;
    tests_passed_ = passed;
    tests_done_ = ran;
    publishStatus("finished");
    // What a clean exit leaves retained: offline, with how the campaign ended.
    lab::StatusInfo off = statusInfo("offline");
    telemetry_->setOffline(lab::statusJson(telemetry_->bench(), off));
  }

  std::vector<std::string> takeNotices() override {
    std::vector<std::string> out;
    if (telemetry_) out = telemetry_->takeNotices();
    if (sync_) {
      for (auto& n : sync_->takeNotices()) out.push_back(std::move(n));
    }
    return out;
  }

 private:
  lab::StatusInfo statusInfo(const std::string& state) const {
    lab::StatusInfo s;
    s.state = state;
    s.campaign = campaign_;
    s.payload_serial = serial_;
    s.test_count = test_count_;
    s.tests_done = tests_done_;
    if (!run_.run_uuid.empty()) {  // a test under way (or the one that aborted)
      s.test_index = run_.test_index;
      s.test = run_.test_name;
      s.segment = segment_;
      s.run_uuid = run_.run_uuid;
    }
    if (!campaign_verdict_.empty()) {
      s.campaign_verdict = campaign_verdict_;
      s.tests_passed = tests_passed_;
    }
    return s;
  }

  void publishStatus(const std::string& state) {
    if (!telemetry_) return;
    telemetry_->status(lab::statusJson(telemetry_->bench(), statusInfo(state)));
  }

  std::ostream& out_;
  std::string campaign_, serial_;
  std::unique_ptr<lab::Telemetry> telemetry_;
  std::unique_ptr<LabSync> sync_;
  RunStart run_;
  std::string segment_, state_;
  int test_count_ = 0, tests_done_ = 0, tests_passed_ = 0;
  std::string campaign_verdict_;
  std::chrono::steady_clock::time_point last_progress_{};
};

}  // namespace

std::optional<campaign::LabSettings> labSettings(const campaign::Campaign& c,
                                                 const LabOverrides& o) {
  campaign::LabSettings lab = c.lab.value_or(campaign::LabSettings{});
  auto check = [](const std::string& flag, const std::string& text,
                  std::initializer_list<const char*> schemes) {
    if (const auto problem = serverAddressProblem(text, schemes); !problem.empty())
      throw InputError(flag, 0, "", problem);
  };
  if (!o.broker.empty()) check("--lab-broker", o.broker, {"mqtt", "mqtts"});
  if (!o.database.empty()) check("--lab-database", o.database, {"postgresql", "postgres"});
  for (const char ch : o.bench) {
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_' || ch == '.'))
      throw InputError("--lab-bench", 0, "",
                       "'" + o.bench + "': a bench id is letters, digits, '-', '_' and '.'");
  }
  if (!o.broker.empty()) lab.broker = o.broker;
  if (!o.database.empty()) lab.database = o.database;
  if (!o.bench.empty()) lab.bench = o.bench;
  if (lab.broker.empty() && lab.database.empty()) return std::nullopt;
  if (lab.bench.empty()) lab.bench = defaultBenchId();
  return lab;
}

std::unique_ptr<bench::RunObserver> makeLabLink(const campaign::LabSettings& lab,
                                                const campaign::Campaign& c, const std::string& db,
                                                std::ostream& out) {
  return std::make_unique<LabLink>(lab, c, db, out);
}

}  // namespace tvac::apps
