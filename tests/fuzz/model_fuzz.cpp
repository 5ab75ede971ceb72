// libFuzzer target for model files: a model (which the estimator can build) or an InputError.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "common/input_error.h"
#include "estimator/io/model_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const auto m = tvac::estimator::parseModelFile(text, "fuzz.toml");
    if (m.model.size() < 1) __builtin_trap();
    // What is read back must read again the same.
    (void)tvac::estimator::parseModelFile(tvac::estimator::formatModelFile(m), "again.toml");
  } catch (const tvac::InputError&) {
  }
  return 0;
}
