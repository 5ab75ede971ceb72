// libFuzzer target for the ASCII instrument parsers: TPG, Fluke 1529 and Espec replies.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "drivers/espec/protocol.h"
#include "drivers/fluke_1529/protocol.h"
#include "drivers/pfeiffer_tpg/protocol.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tvac::drivers;
  const std::string_view line(reinterpret_cast<const char*>(data), size);
  (void)tpg::parseHandshake(line);
  (void)tpg::parseReading(line);
  (void)tpg::parseUnit(line);
  (void)tpg::parseErrorWord(line);
  if (auto r = fluke1529::parseStamped(line); r && (r->channel < 1 || r->channel > 4)) {
    __builtin_trap();
  }
  (void)fluke1529::parseIdentity(line);
  (void)espec::parseTemp(line);
  (void)espec::parseMode(line);
  (void)espec::parseAck(line);
  return 0;
}
