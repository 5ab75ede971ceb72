#include "apps/start_simulators.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "drivers/transport/connection.h"
#include "estimator/thermal_model.h"
#include "payload_formats/format.h"
#include "sim/server.h"

extern char** environ;

namespace tvac::apps {
namespace {

constexpr const char* kPrefix = "tvac-bench-sim-";
constexpr const char* kOwnerFile = "owner.pid";

bool alive(long pid) {
  return pid > 0 && (::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM);
}

// Where the simulators' folders go: $TMPDIR, as for any temporary file, else /tmp.
std::string tempBase() {
  const char* t = std::getenv("TMPDIR");
  return t && *t ? t : "/tmp";
}

// A bench killed with -9 leaves its simulators' folder behind: the next one removes every
// folder whose owner is gone (and, from versions without an owner file, any older than a day).
void removeStaleFolders() {
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(tempBase(), ec)) {
    const auto name = entry.path().filename().string();
    if (!name.starts_with(kPrefix) || !entry.is_directory(ec)) continue;
    long pid = 0;
    std::ifstream owner(entry.path() / kOwnerFile);
    bool stale = false;
    if (owner >> pid) {
      stale = !alive(pid);
    } else {
      const auto age = std::filesystem::file_time_type::clock::now() -
                       std::filesystem::last_write_time(entry.path(), ec);
      stale = !ec && age > std::chrono::hours(24);
    }
    if (stale) std::filesystem::remove_all(entry.path(), ec);
  }
}

std::string makeDir() {
  removeStaleFolders();
  std::string tmpl = (std::filesystem::path(tempBase()) / kPrefix).string() + "XXXXXX";
  if (!mkdtemp(tmpl.data())) throw std::runtime_error("cannot create a folder for the simulators");
  std::ofstream(std::filesystem::path(tmpl) / kOwnerFile) << ::getpid() << "\n";
  return tmpl;
}

/// Removes `dir` once this process is gone, however it goes (kill -9 included): a shell that
/// waits for the end of a pipe only this process writes to. The kernel closes the pipe when the
/// process dies, the shell's `read` returns and `rm` runs. Returns the pipe's write end (-1 if no
/// watcher could be started: then the next bench's removeStaleFolders() is the fallback).
int watchFolder(const std::string& dir, pid_t& watcher) {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) return -1;
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[0], STDIN_FILENO);  // dup2 clears CLOEXEC
  posix_spawn_file_actions_addclosefrom_np(&actions, 3);  // no record lock nor pty held open
  const char* argv[] = {"sh", "-c", "read _; rm -rf -- \"$0\"", dir.c_str(), nullptr};
  // A process group of its own: a Ctrl-C at the terminal goes to the bench, which cleans up
  // itself, not to its watcher.
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attr, 0);
  const int rc =
      ::posix_spawn(&watcher, "/bin/sh", &actions, &attr, const_cast<char* const*>(argv), environ);
  posix_spawnattr_destroy(&attr);
  posix_spawn_file_actions_destroy(&actions);
  ::close(fds[0]);
  if (rc != 0) {
    ::close(fds[1]);
    return -1;
  }
  return fds[1];
}

// What keeps the simulators running: the server's thread, then the folder (and its watcher).
struct Running {
  std::string dir;
  std::unique_ptr<sim::BackgroundSim> sim;
  int watch_fd = -1;
  pid_t watcher = -1;
  ~Running() {
    sim.reset();
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
    if (watch_fd >= 0) {
      ::close(watch_fd);  // the watcher finds nothing left to remove and ends
      int status = 0;
      ::waitpid(watcher, &status, 0);
    }
  }
};

}  // namespace

bench::Simulators startSimulators(const campaign::Campaign& c, const bench::SimulatorTiming& timing,
                                  std::uint64_t seed) {
  auto running = std::make_shared<Running>();
  running->dir = makeDir();
  running->watch_fd = watchFolder(running->dir, running->watcher);
  sim::SimOptions o;
  o.dir = running->dir;
  o.manual_clock = timing.lockstep;  // lockstep: the bench's clock moves theirs
  if (!timing.lockstep) o.speed = timing.speed;
  o.world.twin.seed = seed;
  o.payload_rate_hz = 1.0 / c.payload_period_s;
  o.payload_format = c.instruments.at("payload").format;  // the frames the bench expects
  // Each instrument simulated as the driver the campaign names (a driver with no simulator is
  // refused here, before anything starts).
  for (const auto& [role, instrument] : c.instruments) o.drivers[role] = instrument.driver;
  // An instrument on tcp:// is simulated on that port of the loopback (the F4T in Modbus TCP);
  // the others on ptys.
  for (const auto& [role, instrument] : c.instruments) {
    if (!instrument.connection.starts_with("tcp://")) continue;
    const auto conn = drivers::parseConnection(instrument.connection);
    if (conn.host != "127.0.0.1" && conn.host != "localhost")
      throw std::runtime_error("the " + role + " is on " + instrument.connection +
                               ": with --simulate a tcp:// instrument must be on 127.0.0.1 (the "
                               "simulator listens there), or on a serial line");
    o.tcp_ports[role] = conn.port;
  }
  // The simulated payload is the simulators' own (Table 3 off by up to 20 %, from the seed), not
  // the model the campaign's estimator uses: calibrating that model must not change the payload.
  running->sim = std::make_unique<sim::BackgroundSim>(estimator::ThermalModel::paperTable3(), o);
  bench::Simulators out{running->dir, running, {}};
  if (timing.lockstep) {
    sim::SimServer* server = &running->sim->server();  // lives as long as `running`
    out.advance = [server](double t_s) { server->advanceTo(t_s); };
  }
  return out;
}

}  // namespace tvac::apps
