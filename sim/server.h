#pragma once
/// tvac-sim's engine: one pseudo-terminal per instrument, each at a stable symlink path, all
/// over one shared World on an accelerated clock, with faults injected per device.
///
/// Thread contract: run() owns the World and the devices; other threads only talk to the
/// instruments over their pseudo-terminals (and may set the stop flag).

#include <poll.h>

#include <atomic>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "sim/device.h"
#include "sim/world.h"

namespace tvac::payload_format {
struct Format;
}

namespace tvac::sim {

/// Faults for one device. Probabilities are per reply (per frame for the payload); times are
/// simulated seconds; a negative time means never.
struct FaultSpec {
  double drop = 0.0;               ///< a reply is not sent
  double delay_ms = 0.0;           ///< every reply waits this long (real time) before it is sent
  double corrupt = 0.0;            ///< one byte of a reply is flipped
  double error = 0.0;              ///< the request gets the device's refusal (exception, NAK, NA:)
  double stuck_at_s = -1.0;        ///< from this simulated time the measured value freezes
  double stuck_sensor = -1.0;      ///< payload: only this node's reading freezes (-1: every value)
  double stuck_for_s = -1.0;       ///< ... and moves again this much later (-1: never)
  double heater_fail_at_s = -1.0;  ///< payload: from here the heater delivers nothing, while its
                                   ///< command is still reported (a broken element or wire)
  double spike_at_s = -1.0;        ///< payload: the first frame from here reports one node off,
  double spike_sensor = 3.0;       ///< ... this node (default the surface),
  double spike_c = 10.0;           ///< ... by this much, K (a glitch with a valid checksum)
  /// Payload: each sensor reads this much above its node's temperature, K (a calibration
  /// offset, there from the start; the soak measures it, docs/estimator.md section 8.11).
  double offset0_c = 0.0, offset1_c = 0.0, offset2_c = 0.0, offset3_c = 0.0;
  double hangup_at_s = -1.0;   ///< at this simulated time the device hangs up ...
  double hangup_for_s = 10.0;  ///< ... and comes back this much later (on a new pty)
  // How instruments misbehave on a live line (PROTOCOLS.md):
  double late = 0.0;               ///< a reply is held back late_ms, past the driver's timeout
  double late_at_s = -1.0;         ///< ... or only the first reply from this time on
  double late_ms = 1500.0;         ///< how late, real milliseconds
  double unsolicited = 0.0;        ///< a line (a frame) nobody asked for comes before a reply
  double unsolicited_at_s = -1.0;  ///< ... or only before the first reply from this time on
  double power_cycle_at_s = -1.0;  ///< the device restarts with its line still connected
  double mute_at_s = -1.0;         ///< from here the device keeps its line open and says nothing
  double mute_for_s = -1.0;        ///< ... for this long (-1: for good)
  double garbage_at_s = -1.0;      ///< from here every reply is garbage (as after a baud change)
  double garbage_for_s = -1.0;     ///< ... for this long (-1: for good)
  /// From here one reply is held back and sent just before the next one: late by one request,
  /// arriving in the next reply's place with a shape the next request accepts.
  double shift_at_s = -1.0;
  double warm_up_s = 5.0;      ///< how long a power-cycled device refuses requests
  double profile_at_s = -1.0;  ///< chamber: its stored profile starts at its panel
  /// Payload: its clock runs this much fast (+0.01: 1 %) or slow against the plant's; it sends
  /// a frame every period of its own clock, stamped by it.
  double clock_drift = 0.0;
  /// Payload: each frame is taken this fraction of a period off its instant (uniform, at most
  /// 0.45) and stamped with the time it was taken.
  double clock_jitter = 0.0;
  /// Chamber (F4T): what terminating its running profile does; the stored profile 1 holds
  /// 15 °C and 90 kPa.
  EndAction end_action = EndAction::kUser;
};

/// "drop=0.1,delay_ms=50,end_action=hold"; throws std::invalid_argument naming the bad key or
/// value.
FaultSpec parseFaultSpec(const std::string& text);
/// Every fault key with its meaning, for help texts and error messages.
std::string faultKeys();
/// A TOML file with one table per device: [gauge] drop = 0.1. Throws InputError.
std::map<std::string, FaultSpec> loadFaultFile(const std::string& path);

struct SimOptions {
  std::string dir = "/tmp/tvac-sim";  ///< where the stable symlinks go
  double speed = 1.0;                 ///< simulated seconds per real second
  WorldConfig world;
  /// The driver each device stands in for (device -> driver name, sim/registry.cpp).
  std::map<std::string, std::string> drivers = {{"chamber", "watlow-f4t"},
                                                {"gauge", "pfeiffer-tpg"},
                                                {"reference", "fluke-1529"},
                                                {"payload", "tvac-payload"}};
  double payload_rate_hz = 1.0;
  /// The payload's telemetry format (payload_formats/format.h); none: the bench's own $TVP.
  std::shared_ptr<const payload_format::Format> payload_format;
  std::map<std::string, FaultSpec> faults;  ///< by device name
  /// Devices served on a loopback TCP port instead of a pty (device -> port; 0: a free one):
  /// the F4T then speaks Modbus TCP, the others their own protocol on the raw socket.
  std::map<std::string, int> tcp_ports;
  /// Tests: simulated time moves only through setTime(), not with the real clock.
  bool manual_clock = false;
};

/// Device names, also the symlink names: chamber, gauge, reference, payload.
const std::vector<std::string>& deviceNames();

class SimServer {
 public:
  SimServer(const estimator::ThermalModel& model, SimOptions options);
  ~SimServer();
  SimServer(const SimServer&) = delete;
  SimServer& operator=(const SimServer&) = delete;

  /// Creates the pseudo-terminals and their symlinks; throws std::runtime_error naming the path.
  void start();
  /// Serves until `stop` is set (checked at least every 10 ms).
  void run(const std::atomic<bool>& stop);
  /// Device name -> symlink path.
  std::vector<std::pair<std::string, std::string>> links() const;
  double simTime() const;
  /// How far the world last lagged the simulated clock (0 while it keeps up), simulated seconds.
  double behind_s() const { return behind_s_.load(); }
  /// With manual_clock: moves simulated time to t_s (never backwards). Thread-safe; the
  /// simulators see it before they answer the next request.
  void setTime(double t_s);
  /// With manual_clock: waits until the simulators have caught up with t_s and written
  /// everything due by then (telemetry frames, streams). False if that took longer than
  /// `watchdog_s` real seconds, or the server stopped: it is not waiting for anything slow,
  /// only for its own thread to be scheduled.
  bool waitUntilServed(double t_s, double watchdog_s = 60.0) const;
  /// Lockstep (DESIGN.md, "Time"): setTime(t_s), then waitUntilServed(t_s). Throws
  /// std::runtime_error when the simulators do not serve it (stopped, or stuck past the watchdog).
  void advanceTo(double t_s);

 private:
  struct Endpoint;
  void openPty(Endpoint& e);
  void closePty(Endpoint& e);
  void listenTcp(Endpoint& e, int port);
  /// A client connecting to a TCP endpoint: it replaces the one before (a reconnect).
  void acceptClient(Endpoint& e);
  void emit(Endpoint& e, std::string bytes, std::string_view request, double now);
  /// Telemetry frames due by `now`, each at its own instant.
  void serveTelemetry(double now);
  /// The faults timed to start or end by `now` (stuck, heater, profile, spike, power, hang-up).
  void applyTimedFaults(Endpoint& e, double now);
  /// What is due on the line by now, as much as the pty takes.
  void flushOutput(Endpoint& e);
  /// Waits for requests (or the next output due, or setTime) and answers them; `behind`: no
  /// waiting.
  void serveRequests(bool behind);
  std::vector<pollfd> poll_fds_;
  std::vector<Endpoint*> poll_owners_;

  SimOptions o_;
  World world_;
  std::vector<std::unique_ptr<Endpoint>> endpoints_;
  double t0_real_s_ = 0.0;
  std::atomic<double> manual_time_s_{0.0};
  std::atomic<double> served_s_{-1.0};
  std::atomic<bool> serving_{false};
  mutable std::mutex served_mutex_;
  mutable std::condition_variable served_cv_;
  std::atomic<double> behind_s_{0.0};
  static constexpr double kMaxPass_s = 60.0;
  int wake_[2] = {-1, -1};  // setTime() wakes the loop through this pipe
  bool started_ = false;
};

/// A SimServer serving from a thread of its own from construction until destruction: how the
/// bench's --simulate, the tests and the benchmarks run the simulators in-process.
class BackgroundSim {
 public:
  BackgroundSim(const estimator::ThermalModel& model, SimOptions options);
  ~BackgroundSim();
  BackgroundSim(const BackgroundSim&) = delete;
  BackgroundSim& operator=(const BackgroundSim&) = delete;

  SimServer& server() { return server_; }
  /// The symlink of a device ("chamber", "gauge", "reference", "payload").
  std::string link(const std::string& device) const;

 private:
  SimServer server_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace tvac::sim
