// Driver figures (issue #3). Run from a release build:
//   build/release/benchmarks/bench_drivers
// Targets: one request's round trip over a pty under 1 ms beyond the device's own reply delay
// (the simulators add none unless told); the payload parser at 50 MB/s or more on one core.

#include <benchmark/benchmark.h>

#include <atomic>
#include <cstring>
#include <filesystem>
#include <thread>

#include "drivers/payload/protocol.h"
#include "drivers/registry.h"
#include "drivers/watlow_f4t/instrument.h"
#include "estimator/thermal_model.h"
#include "payload_formats/format.h"
#include "sim/device.h"
#include "sim/server.h"

namespace {

using namespace tvac;

sim::SimOptions manualSim() {
  sim::SimOptions o;
  o.manual_clock = true;
  o.dir = (std::filesystem::temp_directory_path() / "tvac-bench-rtt").string();
  return o;
}

void BM_F4tRoundTripOverPty(benchmark::State& state) {
  sim::BackgroundSim sim(estimator::ThermalModel::paperTable3(), manualSim());
  auto chamber = drivers::makeChamber("watlow-f4t", sim.link("chamber"));
  if (!chamber->configure()) {
    state.SkipWithError("configure failed");
    return;
  }
  auto* f4t = dynamic_cast<drivers::WatlowF4t*>(chamber.get());
  for (auto _ : state) {
    auto r = f4t->readFloat(2820);  // one Modbus request and its reply
    if (!r) {
      state.SkipWithError(r.error().message.c_str());
      break;
    }
    benchmark::DoNotOptimize(*r);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_F4tRoundTripOverPty)->Unit(benchmark::kMicrosecond)->UseRealTime();

void BM_TpgReadOverPty(benchmark::State& state) {
  sim::BackgroundSim sim(estimator::ThermalModel::paperTable3(), manualSim());
  auto gauge = drivers::makePressureGauge("pfeiffer-tpg", sim.link("gauge"));
  if (auto id = gauge->configure(); !id) {
    state.SkipWithError(id.error().message.c_str());
    return;
  }
  for (auto _ : state) {
    auto r = gauge->read();  // mnemonic, ACK, ENQ, data: two round trips
    if (!r) {
      state.SkipWithError(r.error().message.c_str());
      break;
    }
    benchmark::DoNotOptimize(r->pressure_kpa);
  }
}
BENCHMARK(BM_TpgReadOverPty)->Unit(benchmark::kMicrosecond)->UseRealTime();

void BM_PayloadParser(benchmark::State& state) {
  // 1 MiB of realistic frames with varying values.
  std::string stream;
  for (std::uint32_t seq = 0; stream.size() < (1u << 20); ++seq) {
    char body[128];
    std::snprintf(body, sizeof body, "TVP,%u,%u,%.3f,%.3f,%.3f,%.3f,%.3f,%04X", seq, seq * 20,
                  30.0 + seq % 7, 5.0 - seq % 3, 2.0 + seq % 5 * 0.125, -12.0 - seq % 11, 1.5, 0);
    char crc[8];
    std::snprintf(crc, sizeof crc, "%04X",
                  drivers::payload::crc16CcittFalse(
                      {reinterpret_cast<const std::uint8_t*>(body), std::strlen(body)}));
    stream += std::string("$") + body + "*" + crc + "\r\n";
  }
  const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(stream.data()),
                                            stream.size());
  std::uint64_t frames = 0;
  for (auto _ : state) {
    drivers::payload::Parser p;
    // Fed as a serial port delivers it: 4 KiB reads.
    for (std::size_t pos = 0; pos < bytes.size(); pos += 4096) {
      p.feed(bytes.subspan(pos, std::min<std::size_t>(4096, bytes.size() - pos)),
             [&](const drivers::payload::Frame&) { ++frames; });
    }
  }
  benchmark::DoNotOptimize(frames);
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(bytes.size()));
}
BENCHMARK(BM_PayloadParser);

// Each shipped declared format (payload_formats/data): about 1 MiB of its frames, written by the
// simulator's encoder, decoded in 4 KiB reads. Arg: the index in builtinFormatNames().
void BM_DeclaredFormatParser(benchmark::State& state) {
  const auto names = payload_format::builtinFormatNames();
  const auto& name = names.at(static_cast<std::size_t>(state.range(0)));
  const auto format =
      std::make_shared<const payload_format::Format>(payload_format::loadFormat(name));
  std::string stream;
  std::size_t count = 0;
  for (std::uint32_t seq = 0; stream.size() < (1u << 20); ++seq, ++count) {
    sim::PayloadValues v;
    v.sequence = seq;
    v.time_ms = 20ull * seq;
    v.node_c[0] = 30.0 + seq % 7;
    v.node_c[1] = 5.0 - seq % 3;
    v.node_c[2] = 2.0 + seq % 5 * 0.125;
    v.node_c[3] = -12.0 - seq % 11;
    v.heater_w = 1.5;
    stream += sim::encodePayloadFrame(*format, v);
  }
  const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(stream.data()),
                                            stream.size());
  std::uint64_t frames = 0;
  for (auto _ : state) {
    drivers::payload::Parser p(format);
    for (std::size_t pos = 0; pos < bytes.size(); pos += 4096) {
      p.feed(bytes.subspan(pos, std::min<std::size_t>(4096, bytes.size() - pos)),
             [&](const drivers::payload::Frame&) { ++frames; });
    }
  }
  benchmark::DoNotOptimize(frames);
  state.SetLabel(name);
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(bytes.size()));
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * static_cast<double>(count),
                         benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DeclaredFormatParser)->DenseRange(0, 6);

}  // namespace

BENCHMARK_MAIN();
