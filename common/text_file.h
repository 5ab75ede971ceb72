#pragma once
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace tvac {

/// The whole content of a file; throws InputError naming the path when it cannot be read.
std::string readTextFile(const std::string& path);

/// Files compiled into the binary (see tvac_embed in cmake/TvacTargets.cmake).
struct EmbeddedFiles {
  std::optional<std::string_view> (*find)(std::string_view name);
  std::vector<std::string_view> (*names)();
  const char* what;  ///< "model", "profile": for messages
};

/// The text behind a spec: "builtin:NAME" from `builtins`, anything else a file path. An unknown
/// built-in name throws InputError listing the known ones.
std::string readSpec(const std::string& spec, const EmbeddedFiles& builtins);

}  // namespace tvac
