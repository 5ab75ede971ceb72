// libFuzzer target for campaign files: any text is either a campaign or an InputError naming
// the file; nothing else may escape, crash or hang. Relative paths resolve against a folder
// that does not exist, so only built-in profiles and models load.
#include <cstddef>
#include <cstdint>
#include <string>

#include "campaign/campaign.h"
#include "common/input_error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)tvac::campaign::parseCampaign(text, "/nonexistent-fuzz/campaign.toml");
  } catch (const tvac::InputError&) {
  }
  return 0;
}
