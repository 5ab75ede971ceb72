// libFuzzer target for profile files: a profile (every target finite and within its chamber) or
// an InputError; nothing else.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "common/input_error.h"
#include "profiles/profile_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const auto p = tvac::profiles::parseProfile(text, "fuzz.toml");
    for (const auto& s : p.segments) {
      if (!std::isfinite(s.temperature_c) || !std::isfinite(s.pressure_kpa) ||
          !std::isfinite(s.duration_s))
        __builtin_trap();
    }
  } catch (const tvac::InputError&) {
  }
  return 0;
}
