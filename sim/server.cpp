#include "sim/server.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <pty.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <chrono>
#include <cstring>
#include <deque>
#include <filesystem>
#include <stdexcept>
#include <thread>

#include "common/toml_reader.h"

namespace tvac::sim {
namespace {

double realNow_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Every numeric fault key, as data: the parser, the TOML reader and the help read this table.
enum class Kind {
  kProbability,
  kTime,
  kDuration,
  kDelay,
  kNode,
  kKelvin,
  kOffset,
  kDrift,
  kJitter
};
struct FaultKey {
  const char* name;
  double FaultSpec::*field;
  Kind kind;
};
constexpr FaultKey kFaultKeys[] = {
    {"drop", &FaultSpec::drop, Kind::kProbability},
    {"delay_ms", &FaultSpec::delay_ms, Kind::kDelay},
    {"corrupt", &FaultSpec::corrupt, Kind::kProbability},
    {"error", &FaultSpec::error, Kind::kProbability},
    {"stuck_at_s", &FaultSpec::stuck_at_s, Kind::kTime},
    {"stuck_sensor", &FaultSpec::stuck_sensor, Kind::kNode},
    {"stuck_for_s", &FaultSpec::stuck_for_s, Kind::kDuration},
    {"heater_fail_at_s", &FaultSpec::heater_fail_at_s, Kind::kTime},
    {"spike_at_s", &FaultSpec::spike_at_s, Kind::kTime},
    {"spike_sensor", &FaultSpec::spike_sensor, Kind::kNode},
    {"spike_c", &FaultSpec::spike_c, Kind::kKelvin},
    {"offset0_c", &FaultSpec::offset0_c, Kind::kOffset},
    {"offset1_c", &FaultSpec::offset1_c, Kind::kOffset},
    {"offset2_c", &FaultSpec::offset2_c, Kind::kOffset},
    {"offset3_c", &FaultSpec::offset3_c, Kind::kOffset},
    {"hangup_at_s", &FaultSpec::hangup_at_s, Kind::kTime},
    {"hangup_for_s", &FaultSpec::hangup_for_s, Kind::kDuration},
    {"late", &FaultSpec::late, Kind::kProbability},
    {"late_at_s", &FaultSpec::late_at_s, Kind::kTime},
    {"late_ms", &FaultSpec::late_ms, Kind::kDelay},
    {"unsolicited", &FaultSpec::unsolicited, Kind::kProbability},
    {"unsolicited_at_s", &FaultSpec::unsolicited_at_s, Kind::kTime},
    {"power_cycle_at_s", &FaultSpec::power_cycle_at_s, Kind::kTime},
    {"mute_at_s", &FaultSpec::mute_at_s, Kind::kTime},
    {"mute_for_s", &FaultSpec::mute_for_s, Kind::kDuration},
    {"garbage_at_s", &FaultSpec::garbage_at_s, Kind::kTime},
    {"garbage_for_s", &FaultSpec::garbage_for_s, Kind::kDuration},
    {"shift_at_s", &FaultSpec::shift_at_s, Kind::kTime},
    {"warm_up_s", &FaultSpec::warm_up_s, Kind::kDuration},
    {"profile_at_s", &FaultSpec::profile_at_s, Kind::kTime},
    {"clock_drift", &FaultSpec::clock_drift, Kind::kDrift},
    {"clock_jitter", &FaultSpec::clock_jitter, Kind::kJitter},
};
constexpr const char* kEndAction = "end_action";

void setNumber(FaultSpec& f, const std::string& key, double v, const std::string& where) {
  for (const auto& k : kFaultKeys) {
    if (key != k.name) continue;
    bool good = std::isfinite(v);
    switch (k.kind) {
      case Kind::kProbability:
        if (!(v >= 0.0 && v <= 1.0))
          throw std::invalid_argument(where + ": " + key + " is a probability in [0, 1]");
        break;
      case Kind::kTime:
        break;  // negative: never
      case Kind::kDuration:
        good = good && v > 0.0;
        break;
      case Kind::kDelay:
        good = good && v >= 0.0 && v <= 600000.0;
        break;
      case Kind::kNode:
        good = good && v >= 0 && v <= 3 && v == std::floor(v);
        break;
      case Kind::kKelvin:
        good = good && std::abs(v) <= 1000.0;
        break;
      case Kind::kOffset:
        good = good && std::abs(v) <= 5.0;
        break;
      case Kind::kDrift:
        good = good && std::abs(v) <= 0.1;
        break;
      case Kind::kJitter:
        good = good && v >= 0.0 && v <= 0.45;
        break;
    }
    if (!good) throw std::invalid_argument(where + ": bad value for " + key);
    f.*k.field = v;
    return;
  }
  throw std::invalid_argument(where + ": unknown fault '" + key + "'; known: " + faultKeys());
}

void setEndAction(FaultSpec& f, const std::string& v, const std::string& where) {
  if (v == "user")
    f.end_action = EndAction::kUser;
  else if (v == "off")
    f.end_action = EndAction::kOff;
  else if (v == "hold")
    f.end_action = EndAction::kHold;
  else
    throw std::invalid_argument(where + ": end_action is user, off or hold, not '" + v + "'");
}

}  // namespace

std::string faultKeys() {
  std::string out;
  for (const auto& k : kFaultKeys) out += std::string(out.empty() ? "" : ", ") + k.name;
  return out + ", " + kEndAction;
}

const std::vector<std::string>& deviceNames() {
  static const std::vector<std::string> kNames = {"chamber", "gauge", "reference", "payload"};
  return kNames;
}

FaultSpec parseFaultSpec(const std::string& text) {
  FaultSpec f;
  std::size_t start = 0;
  const std::string where = "fault '" + text + "'";
  while (start < text.size()) {
    const auto comma = text.find(',', start);
    const auto item =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const auto eq = item.find('=');
    if (eq == std::string::npos)
      throw std::invalid_argument(where + ": '" + item + "' needs key=value");
    const auto key = item.substr(0, eq);
    const auto value = item.substr(eq + 1);
    if (key == kEndAction) {
      setEndAction(f, value, where);
    } else {
      double v = 0.0;
      const auto r = std::from_chars(value.data(), value.data() + value.size(), v);
      if (r.ec != std::errc() || r.ptr != value.data() + value.size()) {
        // The key first: a misspelt key is the likelier mistake.
        setNumber(f, key, 0.0, where);
        throw std::invalid_argument(where + ": '" + value + "' is not a number");
      }
      setNumber(f, key, v, where);
    }
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return f;
}

std::map<std::string, FaultSpec> loadFaultFile(const std::string& path) {
  const auto doc = toml::Document::fromFile(path);
  const auto root = doc.root();
  std::vector<std::string_view> names(deviceNames().begin(), deviceNames().end());
  root.rejectUnknownKeys(names);
  std::vector<std::string_view> keys;
  for (const auto& k : kFaultKeys) keys.push_back(k.name);
  keys.push_back(kEndAction);
  std::map<std::string, FaultSpec> out;
  for (const auto& name : deviceNames()) {
    const auto t = root.optionalTable(name);
    if (!t) continue;
    t->rejectUnknownKeys(keys);
    FaultSpec f;
    for (const auto& k : kFaultKeys) {
      if (auto v = t->optionalNumber(k.name)) {
        try {
          setNumber(f, k.name, *v, name);
        } catch (const std::invalid_argument& e) {
          t->fail(k.name, e.what());
        }
      }
    }
    if (auto v = t->optionalString(kEndAction)) {
      try {
        setEndAction(f, *v, name);
      } catch (const std::invalid_argument& e) {
        t->fail(kEndAction, e.what());
      }
    }
    out[name] = f;
  }
  return out;
}

struct SimServer::Endpoint {
  std::string name;
  std::string link;
  std::unique_ptr<DeviceSim> device;
  FaultSpec fault;
  std::mt19937_64 rng;
  int master = -1;  // the pty's master, or a TCP endpoint's connected client (-1: none)
  int slave = -1;
  int listen_fd = -1;  // a TCP endpoint's listening socket
  bool hung = false;
  bool hangup_done = false;
  bool late_done = false;         // late_at_s has struck
  bool unsolicited_done = false;  // unsolicited_at_s has struck
  bool power_cycled = false;
  bool spiked = false;
  bool shift_done = false;  // shift_at_s has struck
  bool profile_done = false;
  std::string held;  // the reply held back by the shift, sent before the next one
  static bool within(double now, double at, double length) {
    return at >= 0.0 && now >= at && (length < 0.0 || now < at + length);
  }
  bool muted(double now) const { return within(now, fault.mute_at_s, fault.mute_for_s); }
  bool garbled(double now) const { return within(now, fault.garbage_at_s, fault.garbage_for_s); }
  struct Pending {
    double due_real_s;
    std::string bytes;
  };
  std::deque<Pending> out;
};

SimServer::SimServer(const estimator::ThermalModel& model, SimOptions options)
    : o_(std::move(options)), world_(model, o_.world) {
  if (!(o_.speed > 0.0)) throw std::invalid_argument("speed must be positive");
  if (!(o_.payload_rate_hz > 0.0)) throw std::invalid_argument("payload rate must be positive");
  for (const auto& [name, f] : o_.faults) {
    if (std::find(deviceNames().begin(), deviceNames().end(), name) == deviceNames().end()) {
      throw std::invalid_argument("fault for unknown device '" + name +
                                  "'; devices: chamber, gauge, reference, payload");
    }
  }
  std::uint64_t k = 0;
  for (const auto& name : deviceNames()) {
    auto e = std::make_unique<Endpoint>();
    e->name = name;
    e->link = (std::filesystem::path(o_.dir) / name).string();
    const auto driver = o_.drivers.find(name);
    if (driver == o_.drivers.end()) throw std::invalid_argument("no driver named for the " + name);
    e->device = findSimulator(driver->second, name).make(world_, o_);
    if (auto it = o_.faults.find(name); it != o_.faults.end()) e->fault = it->second;
    e->device->setEndAction(e->fault.end_action);
    e->device->setWarmUp(e->fault.warm_up_s);
    e->rng.seed(o_.world.twin.seed * 1000003ULL + ++k);
    e->device->setClock(e->fault.clock_drift, e->fault.clock_jitter, e->rng());
    if (name == "payload") {
      const auto& f = e->fault;
      world_.setSensorOffsets({f.offset0_c, f.offset1_c, f.offset2_c, f.offset3_c});
    }
    if (o_.tcp_ports.count(name)) e->device->setTcp(true);
    endpoints_.push_back(std::move(e));
  }
  for (const auto& [name, port] : o_.tcp_ports) {
    if (std::find(deviceNames().begin(), deviceNames().end(), name) == deviceNames().end())
      throw std::invalid_argument("TCP port for unknown device '" + name +
                                  "'; devices: chamber, gauge, reference, payload");
  }
  if (::pipe2(wake_, O_NONBLOCK | O_CLOEXEC) != 0) {
    throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  }
}

SimServer::~SimServer() {
  for (auto& e : endpoints_) {
    closePty(*e);
    if (e->listen_fd >= 0) ::close(e->listen_fd);
  }
  if (wake_[0] >= 0) ::close(wake_[0]);
  if (wake_[1] >= 0) ::close(wake_[1]);
}

void SimServer::openPty(Endpoint& e) {
  int master = -1, slave = -1;
  if (openpty(&master, &slave, nullptr, nullptr, nullptr) != 0) {
    throw std::runtime_error(std::string("openpty failed: ") + std::strerror(errno));
  }
  termios tio{};
  tcgetattr(slave, &tio);
  cfmakeraw(&tio);
  tcsetattr(slave, TCSANOW, &tio);
  fcntl(master, F_SETFL, fcntl(master, F_GETFL) | O_NONBLOCK);
  fcntl(master, F_SETFD, FD_CLOEXEC);
  fcntl(slave, F_SETFD, FD_CLOEXEC);
  const std::string target = ttyname(slave);
  // Replace the link atomically, so that a client never sees it missing while it moves.
  const auto tmp = e.link + ".new";
  std::filesystem::remove(tmp);
  std::error_code ec;
  std::filesystem::create_symlink(target, tmp, ec);
  if (!ec) std::filesystem::rename(tmp, e.link, ec);
  if (ec) {
    ::close(master);
    ::close(slave);
    throw std::runtime_error("cannot create " + e.link + ": " + ec.message());
  }
  e.master = master;
  e.slave = slave;  // kept open: reads on the master fail with EIO while no client has it open
}

void SimServer::listenTcp(Endpoint& e, int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
      ::listen(fd, 1) != 0) {
    const std::string why = std::strerror(errno);
    if (fd >= 0) ::close(fd);
    throw std::runtime_error("cannot listen on 127.0.0.1:" + std::to_string(port) + " for the " +
                             e.name + ": " + why);
  }
  socklen_t len = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  e.listen_fd = fd;
  e.link = "tcp://127.0.0.1:" + std::to_string(ntohs(a.sin_port));
}

void SimServer::acceptClient(Endpoint& e) {
  const int c = ::accept4(e.listen_fd, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
  if (c < 0) return;
  const int one = 1;
  ::setsockopt(c, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  if (e.master >= 0) ::close(e.master);
  e.master = c;
  e.out.clear();
}

void SimServer::closePty(Endpoint& e) {
  if (e.listen_fd >= 0) {
    // A TCP endpoint: the client is cut off (a hang-up); the port stays open for the next.
    if (e.master >= 0) ::close(e.master);
    e.master = -1;
    e.out.clear();
    return;
  }
  if (e.master >= 0) ::close(e.master);
  if (e.slave >= 0) ::close(e.slave);
  e.master = e.slave = -1;
  std::error_code ec;
  std::filesystem::remove(e.link, ec);
  e.out.clear();
}

void SimServer::start() {
  std::error_code ec;
  std::filesystem::create_directories(o_.dir, ec);
  if (ec) throw std::runtime_error("cannot create " + o_.dir + ": " + ec.message());
  for (auto& e : endpoints_) {
    if (auto it = o_.tcp_ports.find(e->name); it != o_.tcp_ports.end())
      listenTcp(*e, it->second);
    else
      openPty(*e);
  }
  t0_real_s_ = realNow_s();
  started_ = true;
  serving_ = true;  // from here a lockstep caller may wait for run()
}

std::vector<std::pair<std::string, std::string>> SimServer::links() const {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& e : endpoints_) out.emplace_back(e->name, e->link);
  return out;
}

double SimServer::simTime() const {
  if (o_.manual_clock) return manual_time_s_.load();
  return o_.speed * (realNow_s() - t0_real_s_);
}

void SimServer::setTime(double t_s) {
  double cur = manual_time_s_.load();
  while (t_s > cur && !manual_time_s_.compare_exchange_weak(cur, t_s)) {
  }
  const char b = 1;
  if (wake_[1] >= 0) (void)!::write(wake_[1], &b, 1);
}

bool SimServer::waitUntilServed(double t_s, double watchdog_s) const {
  std::unique_lock lock(served_mutex_);
  return served_cv_.wait_for(lock, std::chrono::duration<double>(watchdog_s), [&] {
    return served_s_.load() >= t_s || !serving_.load();
  }) && served_s_.load() >= t_s;
}

void SimServer::advanceTo(double t_s) {
  setTime(t_s);
  if (!waitUntilServed(t_s)) {
    throw std::runtime_error(serving_.load() ? "the simulators did not serve simulated time " +
                                                   std::to_string(t_s) + " s within a minute"
                                             : std::string("the simulators have stopped"));
  }
}

void SimServer::emit(Endpoint& e, std::string bytes, std::string_view request, double now) {
  if (bytes.empty() || e.muted(now)) return;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const bool reply = !request.empty();
  if (reply && e.fault.error > 0.0 && u(e.rng) < e.fault.error) {
    std::string refusal = e.device->errorReply(request);
    if (!refusal.empty()) bytes = std::move(refusal);
  }
  if (e.garbled(now)) {
    // What a wrong baud rate makes of a reply: bytes with the high bit set, the line end kept
    // (a receiver still sees lines, none of them readable).
    std::uniform_int_distribution<int> high(0x80, 0xFE);
    const std::size_t keep = bytes.ends_with("\r\n") ? 2 : 0;
    for (std::size_t i = 0; i + keep < bytes.size(); ++i) bytes[i] = static_cast<char>(high(e.rng));
  }
  if (e.fault.drop > 0.0 && u(e.rng) < e.fault.drop) return;
  if (e.fault.corrupt > 0.0 && u(e.rng) < e.fault.corrupt) {
    std::uniform_int_distribution<std::size_t> at(0, bytes.size() - 1);
    std::uniform_int_distribution<int> bit(0, 7);
    bytes[at(e.rng)] ^= static_cast<char>(1 << bit(e.rng));
  }
  double hold_ms = e.fault.delay_ms;
  if (reply) {
    const bool once =
        e.fault.unsolicited_at_s >= 0.0 && now >= e.fault.unsolicited_at_s && !e.unsolicited_done;
    if (once || (e.fault.unsolicited > 0.0 && u(e.rng) < e.fault.unsolicited)) {
      e.unsolicited_done = e.unsolicited_done || once;
      bytes = e.device->unsolicited(now) + bytes;
    }
    if (!e.held.empty()) {
      bytes = std::move(e.held) + bytes;  // the one held back, then this request's own
      e.held.clear();
    } else if (e.fault.shift_at_s >= 0.0 && now >= e.fault.shift_at_s && !e.shift_done) {
      e.shift_done = true;
      e.held = std::move(bytes);
      return;
    }
    const bool late_once = e.fault.late_at_s >= 0.0 && now >= e.fault.late_at_s && !e.late_done;
    if (late_once || (e.fault.late > 0.0 && u(e.rng) < e.fault.late)) {
      e.late_done = e.late_done || late_once;
      hold_ms += e.fault.late_ms;
    }
  }
  e.out.push_back({realNow_s() + hold_ms / 1000.0, std::move(bytes)});
}

void SimServer::serveTelemetry(double now) {
  // Telemetry is sampled at its own instant: the world moves on to each frame's time (not past
  // it) before the frame is made. At a high speed one pass of the loop spans several frames,
  // and readings taken at the end of the pass would be late by up to that much (at the heater's
  // 2 K/s, 0.3 s late is 0.6 K).
  for (int frames = 0; frames < 4096; ++frames) {
    Endpoint* next = nullptr;
    double due = now;
    for (auto& ep : endpoints_) {
      const double d = ep->device->nextDue();
      if (!ep->hung && d <= due) {
        due = d;
        next = ep.get();
      }
    }
    if (!next) break;
    world_.advanceTo(due);
    emit(*next, next->device->poll(due), {}, due);
  }
}

void SimServer::applyTimedFaults(Endpoint& e, double now) {
  if (e.fault.stuck_at_s >= 0.0 && now >= e.fault.stuck_at_s) {
    const bool over = e.fault.stuck_for_s > 0.0 && now >= e.fault.stuck_at_s + e.fault.stuck_for_s;
    e.device->setStuck(!over, static_cast<int>(e.fault.stuck_sensor));
  }
  if (e.name == "payload" && e.fault.heater_fail_at_s >= 0.0 && now >= e.fault.heater_fail_at_s)
    world_.setHeaterFailed(true);
  if (!e.profile_done && e.fault.profile_at_s >= 0.0 && now >= e.fault.profile_at_s) {
    e.profile_done = true;
    e.device->startStoredProfile(now);
  }
  if (!e.spiked && e.fault.spike_at_s >= 0.0 && now >= e.fault.spike_at_s) {
    e.spiked = true;
    e.device->setSpike(static_cast<int>(e.fault.spike_sensor), e.fault.spike_c);
  }
  if (!e.power_cycled && e.fault.power_cycle_at_s >= 0.0 && now >= e.fault.power_cycle_at_s) {
    e.power_cycled = true;
    e.out.clear();  // what the device had not sent yet dies with it
    e.device->powerCycle(now);
  }
  if (!e.hung && !e.hangup_done && e.fault.hangup_at_s >= 0.0 && now >= e.fault.hangup_at_s) {
    closePty(e);
    e.hung = true;
  }
  if (e.hung && now >= e.fault.hangup_at_s + e.fault.hangup_for_s) {
    if (e.listen_fd < 0) openPty(e);
    e.hung = false;
    e.hangup_done = true;
    e.device->onReconnect(now);
  }
}

void SimServer::flushOutput(Endpoint& e) {
  const double real = realNow_s();
  while (!e.out.empty() && e.out.front().due_real_s <= real) {
    auto& p = e.out.front();
    if (e.master < 0) {  // a TCP endpoint with no client: what it says goes nowhere
      e.out.clear();
      return;
    }
    // A socket's peer may be gone: no SIGPIPE for it (a pty takes write()).
    const ssize_t n = e.listen_fd >= 0
                          ? ::send(e.master, p.bytes.data(), p.bytes.size(), MSG_NOSIGNAL)
                          : ::write(e.master, p.bytes.data(), p.bytes.size());
    if (n < 0) {
      // Nobody reads (the pty buffer is full): like a serial line, let old output go rather
      // than hold it forever: the newest 63 replies or frames stay, and the first, which may be
      // half written (tearing it would put a corrupt frame on the line).
      if (e.out.size() > 64) e.out.erase(e.out.begin() + 1, e.out.end() - 63);
      return;
    }
    if (static_cast<std::size_t>(n) < p.bytes.size()) {
      p.bytes.erase(0, static_cast<std::size_t>(n));
      return;
    }
    e.out.pop_front();
  }
}

void SimServer::serveRequests(bool behind) {
  // Kept between passes (no allocation per pass).
  auto& fds = poll_fds_;
  auto& owners = poll_owners_;
  fds.assign(1, {wake_[0], POLLIN, 0});
  owners.assign(1, nullptr);
  double next_due = realNow_s() + 0.01;
  for (auto& ep : endpoints_) {
    if (ep->hung) continue;
    if (ep->listen_fd >= 0) {
      fds.push_back({ep->listen_fd, POLLIN, 0});  // a client connecting
      owners.push_back(ep.get());
    }
    if (ep->master >= 0) {
      fds.push_back({ep->master, POLLIN, 0});
      owners.push_back(ep.get());
    }
    if (!ep->out.empty()) next_due = std::min(next_due, ep->out.front().due_real_s);
  }
  const int wait_ms = behind ? 0 : std::max(0, static_cast<int>((next_due - realNow_s()) * 1000.0));
  if (::poll(fds.data(), fds.size(), wait_ms) <= 0) return;
  const double t = o_.manual_clock ? simTime() : std::min(simTime(), world_.now_s() + kMaxPass_s);
  world_.advanceTo(t);
  for (std::size_t i = 0; i < fds.size(); ++i) {
    if (!(fds[i].revents & POLLIN)) continue;
    if (!owners[i]) {  // woken by setTime(): drain the pipe, go round again
      char sink[64];
      while (::read(wake_[0], sink, sizeof sink) > 0) {
      }
      continue;
    }
    if (fds[i].fd == owners[i]->listen_fd) {
      acceptClient(*owners[i]);
      owners[i]->device->onReconnect(t);
      continue;
    }
    char buf[1024];
    const ssize_t n = ::read(fds[i].fd, buf, sizeof buf);
    if (n == 0 && owners[i]->listen_fd >= 0) {  // the TCP client went: wait for the next
      ::close(owners[i]->master);
      owners[i]->master = -1;
      continue;
    }
    if (n <= 0) continue;
    const std::string_view request(buf, static_cast<std::size_t>(n));
    emit(*owners[i], owners[i]->device->onBytes(request, t), request, t);
  }
}

void SimServer::run(const std::atomic<bool>& stop) {
  if (!started_) start();
  struct Stopped {  // however run() ends, a lockstep waiter is told
    SimServer& s;
    ~Stopped() {
      {
        std::lock_guard lock(s.served_mutex_);
        s.serving_ = false;
      }
      s.served_cv_.notify_all();
    }
  } stopped{*this};
  while (!stop.load()) {
    // On the real clock one pass moves the world on by at most kMaxPass_s: a machine that cannot
    // integrate as fast as the clock asks falls behind (measured) instead of never coming back to
    // see `stop`. (A manual clock moves only as far as the test says.)
    const double asked = simTime();
    const double now = o_.manual_clock ? asked : std::min(asked, world_.now_s() + kMaxPass_s);
    if (asked > now) behind_s_.store(asked - now);
    serveTelemetry(now);
    world_.advanceTo(now);
    for (auto& ep : endpoints_) {
      applyTimedFaults(*ep, now);
      if (ep->hung) continue;
      emit(*ep, ep->device->poll(now), {}, now);
      flushOutput(*ep);
    }
    {
      std::lock_guard lock(served_mutex_);  // so that a waiter cannot miss the notification
      served_s_.store(now);
    }
    served_cv_.notify_all();
    // Behind the clock: no waiting, straight on with the next pass.
    serveRequests(asked > now);
  }
}

BackgroundSim::BackgroundSim(const estimator::ThermalModel& model, SimOptions options)
    : server_(model, std::move(options)) {
  server_.start();
  thread_ = std::thread([this] { server_.run(stop_); });
}

BackgroundSim::~BackgroundSim() {
  stop_ = true;
  thread_.join();
}

std::string BackgroundSim::link(const std::string& device) const {
  for (const auto& [name, path] : server_.links()) {
    if (name == device) return path;
  }
  return "";
}

}  // namespace tvac::sim
