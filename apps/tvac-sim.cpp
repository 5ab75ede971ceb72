// tvac-sim: every bench instrument simulated on its own pseudo-terminal, over one shared plant.
// Exit codes: 0 stopped normally, 1 runtime failure, 2 usage error, 3 bad input file.

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <csignal>
#include <iostream>
#include <thread>

#include "apps/cli/cli.h"
#include "estimator/io/model_file.h"
#include "payload_formats/format.h"
#include "sim/server.h"
#include "version.h"

namespace {

using tvac::cli::Options;

std::atomic<bool> g_stop{false};
extern "C" void onSignal(int) { g_stop = true; }

void declare(Options& o) {
  o.option("dir", "DIR", "where the device links go (default /tmp/tvac-sim)");
  o.option("speed", "N", "simulated seconds per real second (default 1)");
  o.option("seed", "N", "random seed of noise, model mismatch and faults (default 1)");
  o.option(
      "chamber", "DRIVER",
      "the chamber simulated: " + tvac::sim::simulatorList("chamber") + " (default watlow-f4t)");
  o.option("reference", "DRIVER",
           "the reference simulated: " + tvac::sim::simulatorList("reference") +
               " (default fluke-1529)");
  o.option("payload-rate", "HZ", "telemetry frames per simulated second (default 1)");
  o.option("payload-format", "SPEC",
           "the payload's telemetry format: a format file or builtin:NAME (default builtin:tvp; "
           "docs/payload-formats.md)");
  o.option("mismatch", "M", "true payload off the model by up to +-M per parameter (default 0.2)");
  o.option("model", "FILE", "thermal model (default builtin:table3)");
  o.repeatable("fault", "DEV:SPEC", "e.g. gauge:drop=0.1,delay_ms=50 (see docs/simulator.md)");
  o.repeatable("tcp", "DEV=PORT",
               "serve DEV on 127.0.0.1:PORT instead of a pty (0: a free port), e.g. chamber=5020: "
               "the F4T speaks Modbus TCP there");
  o.option("faults", "FILE", "faults from a TOML file, one table per device");
  o.option("duration", "S", "stop after S real seconds (default: run until interrupted)");
}

int run(const Options& args) {
  tvac::sim::SimOptions o;
  o.dir = args.value("dir", o.dir);
  o.speed = args.number("speed", 1.0, tvac::Range{0.0, 1e5, "x", true});
  const long seed = args.integer("seed", 1);
  if (seed < 0) args.fail("--seed must not be negative");
  o.world.twin.seed = static_cast<std::uint64_t>(seed);
  o.world.twin.mismatch =
      args.number("mismatch", o.world.twin.mismatch, tvac::Range{0.0, 1.0, "", false, true});
  // The chamber's driver name (or its short name, "f4t").
  try {
    o.drivers["chamber"] =
        tvac::sim::findSimulator(args.value("chamber", "watlow-f4t"), "chamber").driver;
  } catch (const std::invalid_argument& e) {
    args.fail(std::string("--chamber: ") + e.what());
  }
  try {
    o.drivers["reference"] =
        tvac::sim::findSimulator(args.value("reference", "fluke-1529"), "reference").driver;
  } catch (const std::invalid_argument& e) {
    args.fail(std::string("--reference: ") + e.what());
  }
  o.payload_rate_hz = args.number("payload-rate", 1.0, tvac::Range{0.0, 1000.0, "Hz", true});
  if (auto spec = args.value("payload-format"))
    o.payload_format = std::make_shared<const tvac::payload_format::Format>(
        tvac::payload_format::loadFormat(*spec));
  if (auto f = args.value("faults")) o.faults = tvac::sim::loadFaultFile(*f);
  for (const auto& spec : args.values("fault")) {
    const auto colon = spec.find(':');
    if (colon == std::string::npos) args.fail("--fault takes DEVICE:SPEC, got '" + spec + "'");
    try {
      o.faults[spec.substr(0, colon)] = tvac::sim::parseFaultSpec(spec.substr(colon + 1));
    } catch (const std::invalid_argument& e) {
      args.fail(std::string("--fault: ") + e.what());
    }
  }
  for (const auto& spec : args.values("tcp")) {
    const auto eq = spec.find('=');
    const auto device = spec.substr(0, eq);
    int port = 0;
    if (eq != std::string::npos) {
      const auto text = spec.substr(eq + 1);
      const auto r = std::from_chars(text.data(), text.data() + text.size(), port);
      if (r.ec != std::errc() || r.ptr != text.data() + text.size() || port < 0 || port > 65535)
        args.fail("--tcp takes DEVICE=PORT with a port in 0 ... 65535, got '" + spec + "'");
    }
    const auto& names = tvac::sim::deviceNames();
    if (std::find(names.begin(), names.end(), device) == names.end())
      args.fail("--tcp: unknown device '" + device +
                "'; devices: chamber, gauge, reference, payload");
    o.tcp_ports[device] = port;
  }
  const double duration = args.number("duration", 0.0, tvac::Range{0.0, 1e9, "s"});
  const auto model = tvac::estimator::loadModelFile(args.value("model", "builtin:table3"));

  tvac::sim::SimServer server(model.model, o);
  server.start();
  std::cout << "tvac-sim: " << o.drivers.at("chamber") << " chamber, " << o.drivers.at("gauge")
            << " gauge, " << o.drivers.at("reference") << " reference, payload at "
            << o.payload_rate_hz << " Hz in "
            << (o.payload_format ? "the format " + o.payload_format->name : std::string("$TVP"))
            << "; speed x" << o.speed << ", seed " << seed << "\n";
  for (const auto& [name, link] : server.links()) std::cout << "  " << name << "  " << link << "\n";
  std::cout << "Point the bench at these paths (e.g. connection = \"" << o.dir
            << "/chamber\"), or look at one by hand:\n"
               "  picocom -b 115200 "
            << o.dir
            << "/payload        (telemetry frames)\n"
               "  mbpoll -m rtu -b 9600 -P none -0 -a 1 -r 2820 -c 2 -t 4:float -1 "
            << o.dir
            << "/chamber\n"
               "Ctrl-C stops it; the links are removed on exit."
            << std::endl;
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  std::thread timer;
  if (duration > 0.0) {
    timer = std::thread([duration] {
      const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(duration);
      while (!g_stop && std::chrono::steady_clock::now() < end) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      g_stop = true;
    });
  }
  server.run(g_stop);
  if (timer.joinable()) timer.join();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const tvac::cli::Program program{
      "tvac-sim",
      "",
      tvac::kVersion,
      {{{},
        "",
        "Simulates the bench's instruments, each on a pseudo-terminal at a stable path, over one\n"
        "shared physical model: the chamber, the gauge, the reference thermometer and the\n"
        "payload, each speaking the wire protocol of the instrument it stands in for (--chamber\n"
        "lists the chambers). The chamber's air and pressure follow the set points it receives;\n"
        "the payload reacts physically.",
        declare,
        run}}};
  return tvac::cli::runProgram(program, argc, argv);
}
