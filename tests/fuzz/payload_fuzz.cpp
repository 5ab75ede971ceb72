// libFuzzer target for the payload telemetry parser: any bytes, fed in chunks whose sizes come
// from the input itself, must never crash, hang or grow the parser. Build: the "fuzz" preset;
// run: build/fuzz/tests/fuzz/fuzz_payload -max_total_time=60
#include <cstddef>
#include <cstdint>

#include "drivers/payload/protocol.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  tvac::drivers::payload::Parser parser;
  const std::size_t chunk = 1 + data[0] % 64;
  std::uint64_t frames = 0;
  for (std::size_t pos = 1; pos < size; pos += chunk) {
    const std::size_t n = pos + chunk <= size ? chunk : size - pos;
    parser.feed({data + pos, n}, [&](const tvac::drivers::payload::Frame&) { ++frames; });
  }
  if (frames != parser.stats().frames) __builtin_trap();
  return 0;
}
