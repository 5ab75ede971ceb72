// libFuzzer target for payload format files: any text is either a format or an InputError
// naming the file; nothing else may escape, crash or hang. Seeds: the shipped formats.
#include <cstddef>
#include <cstdint>
#include <string>

#include "common/input_error.h"
#include "payload_formats/format.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)tvac::payload_format::parseFormat(text, "fuzz-format.toml");
  } catch (const tvac::InputError&) {
  }
  return 0;
}
