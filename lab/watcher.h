#pragma once
/// Watching the lab (docs/lab.md): every bench on the broker, from its retained status and its
/// runs' progress (1 Hz) and verdicts, kept as a table the operator's window shows. Read-only:
/// it subscribes, it never publishes. libmosquitto's thread receives; snapshot() may be called
/// from any thread.

#include <chrono>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

struct mosquitto;
struct mosquitto_message;

namespace tvac::lab {

struct BenchView {
  std::string bench, state;  ///< state as the status says: idle, running, paused, aborted, offline
  std::string campaign, payload_serial, test, segment, run;
  int test_index = -1, test_count = 0;
  static constexpr double kNone = std::numeric_limits<double>::quiet_NaN();  ///< not known yet
  double elapsed_s = kNone, remaining_s = kNone, reference_c = kNone, estimate_c = kNone,
         rmse_c = kNone;
  long samples = 0;
  std::string verdict;           ///< the run's verdict ("passed", ...) once it closed; "" before
  std::string campaign_verdict;  ///< the campaign's, once it finished; "" before
  int tests_done = 0, tests_passed = 0;
  double silent_s = 0;  ///< since the last message from this bench
  struct Point {
    double t_s, reference_c, estimate_c;
  };
  std::vector<Point> points;  ///< the current run's progress, at most kPoints, oldest first
  static constexpr std::size_t kPoints = 3600;
};

/// One sample of the followed bench (its .../sample topic).
struct SamplePoint {
  double t_s = 0, reference_c = 0, estimate_c = 0, pressure_kpa = 0, heater_w = 0;
  double node_c[4] = {0, 0, 0, 0};
};

struct WatcherOptions {
  std::string broker;  ///< mqtt://[user@]host[:port] or mqtts://...
  std::string password, ca_file;
};

class LabWatcher {
 public:
  /// Starts connecting (it does not wait); throws InputError for an address it cannot use.
  explicit LabWatcher(WatcherOptions options);
  ~LabWatcher();
  LabWatcher(const LabWatcher&) = delete;
  LabWatcher& operator=(const LabWatcher&) = delete;

  /// Every bench seen, by id.
  std::vector<BenchView> snapshot() const;
  bool connected() const;
  /// Why the broker is not connected ("" when it is): unreachable, or refused and why.
  std::string problem() const;

  /// Also takes every sample of `bench` (its current run's; "" stops): what the window charts
  /// for the bench it shows. The samples collected so far are dropped.
  void follow(const std::string& bench);
  /// The followed bench's samples that arrived since the last call, and its run (a new run
  /// starts the charts again).
  std::vector<SamplePoint> takeSamples(std::string* run = nullptr);

  /// One message as the broker delivers it (public for the tests and the benchmark).
  void handle(const std::string& topic, const std::string& payload);

 private:
  static void onConnect(mosquitto*, void* self, int rc);
  static void onDisconnect(mosquitto*, void* self, int rc);
  static void onMessage(mosquitto*, void* self, const mosquitto_message* m);

  WatcherOptions options_;
  mosquitto* mosq_ = nullptr;
  mutable std::mutex mu_;
  std::map<std::string, BenchView> benches_;
  std::map<std::string, std::chrono::steady_clock::time_point> last_heard_;
  bool connected_ = false;
  std::string problem_;
  std::string followed_, followed_run_;
  std::vector<SamplePoint> samples_;  ///< of the followed bench, not yet taken
  static constexpr std::size_t kMaxSamples = 200000;
};

}  // namespace tvac::lab
