// libFuzzer target for the declared payload formats' decoder: the input's first byte picks one
// of the shipped formats (builtin:tvp, csv, nmea-kv, json-lines, binary, mavlink and
// mavlink-named), its second the chunk
// size, the rest is the byte stream. It must never crash, hang or grow the parser, and every
// frame delivered is counted. Seeds: each format's golden frame behind its selector byte
// (tests/fuzz/seeds/payload-formats).
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "drivers/payload/protocol.h"
#include "payload_formats/format.h"

namespace {

const std::vector<std::shared_ptr<const tvac::payload_format::Format>>& formats() {
  static const auto all = [] {
    std::vector<std::shared_ptr<const tvac::payload_format::Format>> out;
    for (const auto& name : tvac::payload_format::builtinFormatNames())
      out.push_back(std::make_shared<const tvac::payload_format::Format>(
          tvac::payload_format::loadFormat(name)));
    return out;
  }();
  return all;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  tvac::drivers::payload::Parser parser(formats()[data[0] % formats().size()]);
  const std::size_t chunk = 1 + data[1] % 64;
  std::uint64_t frames = 0;
  for (std::size_t pos = 2; pos < size; pos += chunk) {
    const std::size_t n = pos + chunk <= size ? chunk : size - pos;
    parser.feed({data + pos, n}, [&](const tvac::drivers::payload::Frame&) { ++frames; });
  }
  if (frames != parser.stats().frames) __builtin_trap();
  return 0;
}
