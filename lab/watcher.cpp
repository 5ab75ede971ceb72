#include "lab/watcher.h"

#include <mosquitto.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "common/input_error.h"
#include "common/url.h"
#include "lab/mqtt_client.h"

namespace tvac::lab {
namespace {

double number(const nlohmann::json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<double>()
                                          : std::numeric_limits<double>::quiet_NaN();
}

std::string text(const nlohmann::json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_string() ? it->get<std::string>() : std::string();
}

}  // namespace

LabWatcher::LabWatcher(WatcherOptions options) : options_(std::move(options)) {
  const auto broker = parseBroker(options_.broker, "broker");
  mosq_ = newClient(broker, "", true, options_.password, options_.ca_file, this);
  mosquitto_connect_callback_set(mosq_, &LabWatcher::onConnect);
  mosquitto_disconnect_callback_set(mosq_, &LabWatcher::onDisconnect);
  mosquitto_message_callback_set(mosq_, &LabWatcher::onMessage);
  problem_ = "connecting to " + broker.text;
  mosquitto_connect_async(mosq_, broker.host.c_str(), broker.port, 10);
  mosquitto_loop_start(mosq_);
}

LabWatcher::~LabWatcher() {
  mosquitto_disconnect(mosq_);
  mosquitto_loop_stop(mosq_, false);
  mosquitto_destroy(mosq_);
}

void LabWatcher::onConnect(mosquitto* m, void* self, int rc) {
  auto* w = static_cast<LabWatcher*>(self);
  {
    std::lock_guard lock(w->mu_);
    w->connected_ = rc == 0;
    w->problem_ = rc == 0 ? std::string()
                          : "broker " + redactedUrl(w->options_.broker) +
                                " refused: " + mosquitto_connack_string(rc);
  }
  if (rc != 0) return;
  for (const char* topic : {"tvac/v1/+/status", "tvac/v1/+/verdict", "tvac/v1/+/run/+/progress",
                            "tvac/v1/+/run/+/verdict"}) {
    mosquitto_subscribe(m, nullptr, topic, 1);
  }
  std::string followed;
  {
    std::lock_guard lock(w->mu_);
    followed = w->followed_;
  }
  if (!followed.empty()) {
    mosquitto_subscribe(m, nullptr, ("tvac/v1/" + followed + "/run/+/sample").c_str(), 0);
  }
}

void LabWatcher::follow(const std::string& bench) {
  std::string old;
  {
    std::lock_guard lock(mu_);
    if (bench == followed_) return;
    old = followed_;
    followed_ = bench;
    followed_run_.clear();
    samples_.clear();
  }
  // Safe from any thread (libmosquitto's threaded mode); while not connected, onConnect does it.
  if (!old.empty())
    mosquitto_unsubscribe(mosq_, nullptr, ("tvac/v1/" + old + "/run/+/sample").c_str());
  if (!bench.empty()) {
    mosquitto_subscribe(mosq_, nullptr, ("tvac/v1/" + bench + "/run/+/sample").c_str(), 0);
  }
}

std::vector<SamplePoint> LabWatcher::takeSamples(std::string* run) {
  std::lock_guard lock(mu_);
  if (run) *run = followed_run_;
  std::vector<SamplePoint> out;
  out.swap(samples_);
  return out;
}

void LabWatcher::onDisconnect(mosquitto*, void* self, int) {
  auto* w = static_cast<LabWatcher*>(self);
  std::lock_guard lock(w->mu_);
  w->connected_ = false;
  if (w->problem_.empty()) w->problem_ = "broker " + redactedUrl(w->options_.broker) + " lost";
}

void LabWatcher::onMessage(mosquitto*, void* self, const mosquitto_message* m) {
  if (!m->topic || !m->payload) return;
  static_cast<LabWatcher*>(self)->handle(
      m->topic,
      std::string(static_cast<const char*>(m->payload), static_cast<std::size_t>(m->payloadlen)));
}

void LabWatcher::handle(const std::string& topic, const std::string& payload) {
  // tvac/v1/<bench>/status, tvac/v1/<bench>/run/<uuid>/(progress|verdict)
  constexpr std::string_view root = "tvac/v1/";
  if (!topic.starts_with(root)) return;
  const auto slash = topic.find('/', root.size());
  if (slash == std::string::npos) return;
  const std::string bench = topic.substr(root.size(), slash - root.size());
  const std::string rest = topic.substr(slash + 1);
  const auto j = nlohmann::json::parse(payload, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return;
  std::lock_guard lock(mu_);
  auto& v = benches_[bench];
  v.bench = bench;
  last_heard_[bench] = std::chrono::steady_clock::now();
  if (rest == "verdict") {  // the bench's latest (retained): a watcher that came late learns it
    const std::string run = text(j, "run");
    if (!v.run.empty() && run != v.run) return;
    v.run = run;
    v.test = text(j, "test");
    v.test_index = j.value("test_index", -1);
    v.verdict = text(j, "state");
    v.rmse_c = number(j, "rmse_c");
    return;
  }
  if (rest == "status") {
    const std::string run = text(j, "run");
    v.state = text(j, "state");
    v.campaign_verdict = text(j, "campaign_verdict");
    v.tests_done = j.value("tests_done", v.tests_done);
    v.tests_passed = j.value("tests_passed", 0);
    if (v.state == "offline") return;  // keep what it did last
    v.campaign = text(j, "campaign");
    v.payload_serial = text(j, "payload_serial");
    v.test_count = j.value("test_count", v.test_count);
    if (!run.empty()) {
      if (run != v.run) {
        v.points.clear();
        v.verdict.clear();
        v.rmse_c = v.elapsed_s = v.remaining_s = v.reference_c = v.estimate_c = BenchView::kNone;
        v.samples = 0;
      }
      v.run = run;
      v.test = text(j, "test");
      v.segment = text(j, "segment");
      v.test_index = j.value("test_index", -1);
      v.test_count = j.value("test_count", 0);
    }
    return;
  }
  const auto run_end = rest.find('/', 4);
  if (!rest.starts_with("run/") || run_end == std::string::npos) return;
  const std::string run = rest.substr(4, run_end - 4);
  const std::string kind = rest.substr(run_end + 1);
  if (run != v.run) return;  // an older run's retained verdict: not what the bench does now
  if (kind == "sample") {
    if (bench != followed_) return;
    if (run != followed_run_) {
      followed_run_ = run;
      samples_.clear();
    }
    if (samples_.size() >= kMaxSamples) return;  // nobody takes them: the window is not looking
    SamplePoint p;
    p.t_s = number(j, "t_s");
    p.reference_c = number(j, "reference_c");
    p.estimate_c = number(j, "estimate_c");
    p.pressure_kpa = number(j, "pressure_kpa");
    p.heater_w = number(j, "heater_w");
    if (const auto n = j.find("node_c"); n != j.end() && n->is_array() && n->size() == 4) {
      for (int i = 0; i < 4; ++i) {
        const auto& x = (*n)[static_cast<std::size_t>(i)];
        p.node_c[i] = x.is_number() ? x.get<double>() : BenchView::kNone;
      }
    }
    samples_.push_back(p);
  } else if (kind == "progress") {
    v.elapsed_s = number(j, "elapsed_s");
    v.remaining_s = number(j, "remaining_s");
    v.reference_c = number(j, "reference_c");
    v.estimate_c = number(j, "estimate_c");
    v.rmse_c = number(j, "rmse_c");
    v.samples = j.value("samples", 0L);
    v.segment = text(j, "segment");
    if (v.points.size() >= BenchView::kPoints) v.points.erase(v.points.begin());
    v.points.push_back({v.elapsed_s, v.reference_c, v.estimate_c});
  } else if (kind == "verdict") {
    v.verdict = text(j, "state");
    v.rmse_c = number(j, "rmse_c");
  }
}

std::vector<BenchView> LabWatcher::snapshot() const {
  std::lock_guard lock(mu_);
  std::vector<BenchView> out;
  const auto now = std::chrono::steady_clock::now();
  for (const auto& [id, v] : benches_) {
    out.push_back(v);
    const auto it = last_heard_.find(id);
    out.back().silent_s =
        it == last_heard_.end() ? 0.0 : std::chrono::duration<double>(now - it->second).count();
  }
  return out;
}

bool LabWatcher::connected() const {
  std::lock_guard lock(mu_);
  return connected_;
}

std::string LabWatcher::problem() const {
  std::lock_guard lock(mu_);
  return connected_ ? std::string() : problem_;
}

}  // namespace tvac::lab
