#pragma once
/// Live telemetry to the lab's MQTT broker (docs/lab.md, topics tvac/v1/<bench>/...), on
/// libmosquitto. The bench's tick thread only puts a message in a bounded queue (a lock, a push,
/// a notify); a thread of this class publishes it, and libmosquitto's own thread keeps the
/// connection, reconnecting with back-off (1 s doubling to 30 s). While the broker is away, QoS 0
/// messages (samples, progress) are dropped and counted; QoS 1 messages (events, verdicts, the
/// status) wait in the queue and are delivered when it returns. Each outage is reported once,
/// when it ends, as a notice the bench records (takeNotices()).
///
/// Thread contract: every public member may be called from any thread.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

struct mosquitto;

namespace tvac::lab {

struct TelemetryOptions {
  std::string broker;    ///< mqtt://[user@]host[:1883] or mqtts://[user@]host[:8883]
  std::string bench;     ///< this bench's id: the topic level after tvac/v1/
  std::string password;  ///< from lab::loadSecrets, never from the campaign
  std::string ca_file;   ///< mqtts: the CA certificate (PEM) to check the broker against
  std::size_t queue_capacity = 4096;
  int keepalive_s = 10;
};

struct TelemetryCounters {
  std::uint64_t queued = 0, published = 0, dropped = 0, outages = 0;
  bool connected = false;
};

/// The broker's address as messages print it (the password never appears): "mqtt://user@host:1883".
std::string brokerText(const TelemetryOptions& o);

class Telemetry {
 public:
  /// Starts connecting (it does not wait); throws InputError for an address it cannot use.
  explicit Telemetry(TelemetryOptions options);
  /// Publishes the status "offline" (retained; setOffline() may say more in it), waits up to 2 s
  /// for the queue to drain, disconnects.
  ~Telemetry();
  Telemetry(const Telemetry&) = delete;
  Telemetry& operator=(const Telemetry&) = delete;

  /// Waits up to `timeout` for the first connection. nullopt: connected; else why not. A broker
  /// that refuses this bench's user name or password is an error its caller should stop on;
  /// one that is unreachable is a warning (the run goes on, telemetry catches up).
  struct ConnectProblem {
    bool refused = false;  ///< the broker answered and said no (credentials, authorisation)
    std::string message;
  };
  std::optional<ConnectProblem> waitConnected(std::chrono::milliseconds timeout);

  const std::string& bench() const { return options_.bench; }
  /// tvac/v1/<bench>
  std::string topicRoot() const { return "tvac/v1/" + options_.bench; }

  /// Retained, QoS 1; the latest is published again after every reconnect.
  void status(const std::string& json);
  void sample(const std::string& run_uuid, const std::string& json);    ///< QoS 0
  void progress(const std::string& run_uuid, const std::string& json);  ///< QoS 0
  void event(const std::string& run_uuid, const std::string& json);     ///< QoS 1
  /// QoS 1 on the run's topic, and retained on tvac/v1/<bench>/verdict (the latest only: a run's
  /// verdict is not retained, so they do not pile up on the broker; the database has them all).
  void verdict(const std::string& run_uuid, const std::string& json);
  /// The status a clean exit leaves retained (default {"bench":...,"state":"offline"}); the
  /// broker's will, for a vanished bench, stays the plain one.
  void setOffline(const std::string& json);

  /// What the bench should record: one line per outage that ended, and per connection refusal.
  std::vector<std::string> takeNotices();
  TelemetryCounters counters() const;

 private:
  struct Message {
    std::string topic, payload;
    int qos = 0;
    bool retain = false;
  };
  void push(Message m);
  void run();  // the publishing thread
  static void onConnect(mosquitto*, void* self, int rc);
  static void onDisconnect(mosquitto*, void* self, int rc);

  TelemetryOptions options_;
  std::string host_, user_;
  int port_ = 1883;
  mosquitto* mosq_ = nullptr;

  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<Message> queue_;
  std::optional<Message> last_status_;
  bool connected_ = false, ever_connected_ = false, stop_ = false, resend_status_ = false;
  std::string offline_;  ///< setOffline(); empty: the plain one
  int refused_rc_ = 0;
  std::chrono::steady_clock::time_point outage_start_;
  std::uint64_t dropped_at_outage_ = 0;
  std::vector<std::string> notices_;
  TelemetryCounters counters_;
  std::thread worker_;
};

}  // namespace tvac::lab
