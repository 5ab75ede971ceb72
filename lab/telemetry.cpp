#include "lab/telemetry.h"

#include <mosquitto.h>
#include <pthread.h>
#include <sched.h>

#include <cmath>
#include <mutex>

#include "common/input_error.h"
#include "common/url.h"
#include "lab/mqtt_client.h"

namespace tvac::lab {
namespace {

// How long a sample may wait for the publisher's next round.
constexpr auto kBatch = std::chrono::milliseconds(20);

std::string seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", s);
  return buf;
}

// The publisher's threads yield to the bench's: SCHED_BATCH is never woken ahead of a running
// thread (Linux's sched(7)), so a sample handed over does not preempt the tick that made it.
void yieldToTheTick() {
  sched_param none{};
  pthread_setschedparam(pthread_self(), SCHED_BATCH, &none);
}

}  // namespace

std::string brokerText(const TelemetryOptions& o) { return redactedUrl(o.broker); }

Telemetry::Telemetry(TelemetryOptions options) : options_(std::move(options)) {
  if (options_.bench.empty()) throw InputError("[lab]", 0, "bench", "a bench id is needed");
  const auto broker = parseBroker(options_.broker, "--lab-broker");
  host_ = broker.host;
  user_ = broker.user;
  port_ = broker.port;
  // A persistent session under a fixed client id: QoS 1 messages in flight when the link drops
  // are sent again on the next connection.
  mosq_ = newClient(broker, "tvac-bench-" + options_.bench, false, options_.password,
                    options_.ca_file, this);
  // If this bench vanishes (crash, pulled cable), the broker tells every watcher.
  const std::string will_topic = topicRoot() + "/status";
  const std::string will = R"({"bench":")" + options_.bench + R"(","state":"offline"})";
  mosquitto_will_set(mosq_, will_topic.c_str(), static_cast<int>(will.size()), will.data(), 1,
                     true);
  mosquitto_connect_callback_set(mosq_, &Telemetry::onConnect);
  mosquitto_disconnect_callback_set(mosq_, &Telemetry::onDisconnect);
  outage_start_ = std::chrono::steady_clock::now();
  // An unreachable broker is not an error here: the loop keeps trying.
  mosquitto_connect_async(mosq_, host_.c_str(), port_, options_.keepalive_s);
  if (const int rc = mosquitto_loop_start(mosq_); rc != MOSQ_ERR_SUCCESS) {
    mosquitto_destroy(mosq_);
    throw std::runtime_error(std::string("libmosquitto: no network thread: ") +
                             mosquitto_strerror(rc));
  }
  worker_ = std::thread([this] { run(); });
}

Telemetry::~Telemetry() {
  {
    std::unique_lock lock(mu_);
    Message off{
        topicRoot() + "/status",
        offline_.empty() ? R"({"bench":")" + options_.bench + R"(","state":"offline"})" : offline_,
        1, true};
    queue_.push_back(off);
    cv_.notify_all();
    // What is queued goes out if the broker is there (at most 2 s).
    cv_.wait_for(lock, std::chrono::seconds(2), [&] { return queue_.empty() || !connected_; });
    stop_ = true;
    cv_.notify_all();
  }
  worker_.join();
  mosquitto_disconnect(mosq_);
  mosquitto_loop_stop(mosq_, false);
  mosquitto_destroy(mosq_);
}

void Telemetry::onConnect(mosquitto*, void* self, int rc) {
  yieldToTheTick();  // libmosquitto's network thread, the one that calls back
  auto* t = static_cast<Telemetry*>(self);
  std::lock_guard lock(t->mu_);
  if (rc != 0) {
    // The broker answered and refused: say it once per refusal code.
    if (t->refused_rc_ != rc) {
      t->notices_.push_back("broker " + brokerText(t->options_) + " refused user '" +
                            (t->user_.empty() ? std::string("(none)") : t->user_) +
                            "': " + mosquitto_connack_string(rc));
    }
    t->refused_rc_ = rc;
    t->cv_.notify_all();
    return;
  }
  t->refused_rc_ = 0;
  t->connected_ = t->counters_.connected = true;
  if (t->ever_connected_) {
    const double away =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t->outage_start_).count();
    t->notices_.push_back("broker " + brokerText(t->options_) + " back after " + seconds(away) +
                          " s; " + std::to_string(t->counters_.dropped - t->dropped_at_outage_) +
                          " sample/progress message(s) dropped while it was away, events kept");
  }
  // After an outage the will may have replaced the status: the latest goes again. (Not on the
  // first connection: a status published before it is still queued, and went twice.)
  if (t->ever_connected_) t->resend_status_ = true;
  t->ever_connected_ = true;
  t->cv_.notify_all();
}

void Telemetry::onDisconnect(mosquitto*, void* self, int) {
  auto* t = static_cast<Telemetry*>(self);
  std::lock_guard lock(t->mu_);
  if (t->connected_) {
    ++t->counters_.outages;
    t->outage_start_ = std::chrono::steady_clock::now();
    t->dropped_at_outage_ = t->counters_.dropped;
  }
  t->connected_ = t->counters_.connected = false;
  t->cv_.notify_all();
}

std::optional<Telemetry::ConnectProblem> Telemetry::waitConnected(
    std::chrono::milliseconds timeout) {
  std::unique_lock lock(mu_);
  cv_.wait_for(lock, timeout, [&] { return connected_ || refused_rc_ != 0; });
  if (connected_) return std::nullopt;
  if (refused_rc_ != 0) {
    return ConnectProblem{true, "broker " + brokerText(options_) + " refused user '" +
                                    (user_.empty() ? std::string("(none)") : user_) +
                                    "': " + mosquitto_connack_string(refused_rc_) +
                                    " (the password comes from TVAC_LAB_MQTT_PASSWORD or the "
                                    "secrets file, docs/lab.md)"};
  }
  return ConnectProblem{false, "broker " + brokerText(options_) + " not reachable within " +
                                   seconds(std::chrono::duration<double>(timeout).count()) +
                                   " s; the run goes on and telemetry follows when it answers"};
}

void Telemetry::push(Message m) {
  std::lock_guard lock(mu_);
  if (m.qos == 0 && !connected_) {
    ++counters_.dropped;
    return;
  }
  if (queue_.size() >= options_.queue_capacity) {
    // Full: a sample gives way first; a QoS 1 message pushes out the oldest sample, else the
    // oldest message.
    if (m.qos == 0) {
      ++counters_.dropped;
      return;
    }
    auto victim = queue_.begin();
    for (auto it = queue_.begin(); it != queue_.end(); ++it) {
      if (it->qos == 0) {
        victim = it;
        break;
      }
    }
    queue_.erase(victim);
    ++counters_.dropped;
  }
  const bool urgent = m.qos > 0;
  queue_.push_back(std::move(m));
  ++counters_.queued;
  // Samples and progress wait for the publisher's next round (kBatch): waking it for each one
  // would hand the CPU to it in the middle of the tick. Events and status go at once.
  if (urgent) cv_.notify_all();
}

void Telemetry::status(const std::string& json) {
  Message m{topicRoot() + "/status", json, 1, true};
  {
    std::lock_guard lock(mu_);
    last_status_ = m;
  }
  push(std::move(m));
}

void Telemetry::sample(const std::string& run, const std::string& json) {
  push({topicRoot() + "/run/" + run + "/sample", json, 0, false});
}

void Telemetry::progress(const std::string& run, const std::string& json) {
  push({topicRoot() + "/run/" + run + "/progress", json, 0, false});
}

void Telemetry::event(const std::string& run, const std::string& json) {
  push({topicRoot() + "/run/" + run + "/event", json, 1, false});
}

void Telemetry::verdict(const std::string& run, const std::string& json) {
  push({topicRoot() + "/run/" + run + "/verdict", json, 1, false});
  push({topicRoot() + "/verdict", json, 1, true});
}

void Telemetry::setOffline(const std::string& json) {
  std::lock_guard lock(mu_);
  offline_ = json;
}

std::vector<std::string> Telemetry::takeNotices() {
  std::lock_guard lock(mu_);
  std::vector<std::string> out;
  out.swap(notices_);
  return out;
}

TelemetryCounters Telemetry::counters() const {
  std::lock_guard lock(mu_);
  return counters_;
}

void Telemetry::run() {
  yieldToTheTick();
  std::unique_lock lock(mu_);
  for (;;) {
    auto ready = [&] { return stop_ || (connected_ && (!queue_.empty() || resend_status_)); };
    if (!ready()) {
      cv_.wait_for(lock, kBatch);
      continue;
    }
    if (stop_) return;
    Message m;
    if (resend_status_) {
      resend_status_ = false;
      if (!last_status_) continue;
      m = *last_status_;
    } else {
      m = std::move(queue_.front());
      queue_.pop_front();
    }
    lock.unlock();
    const int rc =
        mosquitto_publish(mosq_, nullptr, m.topic.c_str(), static_cast<int>(m.payload.size()),
                          m.payload.data(), m.qos, m.retain);
    lock.lock();
    if (rc == MOSQ_ERR_SUCCESS) {
      ++counters_.published;
    } else if (m.qos > 0 && (rc == MOSQ_ERR_NO_CONN || rc == MOSQ_ERR_CONN_LOST)) {
      // Lost the link between the check and the send: keep it for the next connection.
      queue_.push_front(std::move(m));
      connected_ = counters_.connected = false;
    } else {
      ++counters_.dropped;
    }
    cv_.notify_all();  // the destructor waits for the queue to drain
  }
}

}  // namespace tvac::lab
