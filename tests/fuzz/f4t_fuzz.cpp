// libFuzzer target for the F4T Modbus RTU reply parser (see payload_fuzz.cpp for how to run).
#include <cstddef>
#include <cstdint>
#include <string>

#include "drivers/watlow_f4t/protocol.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace f4t = tvac::drivers::f4t;
  std::string error;
  for (std::uint8_t function : {f4t::kReadHolding, f4t::kWriteSingle, f4t::kWriteMultiple}) {
    const std::span<const std::uint8_t> frame(data, size);
    (void)f4t::replyLength(function, frame);
    if (auto r = f4t::parseReply(frame, 1, function, error); r && !r->exception) {
      if (function == f4t::kReadHolding && 2 * r->registers.size() + 5 != size) __builtin_trap();
    }
  }
  return 0;
}
