#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace tvac {

/// Input files are at most this big unless a reader says otherwise (a campaign, profile or model
/// is a few KiB; a cap keeps "/dev/zero" or a wrong file from eating memory).
inline constexpr std::uintmax_t kMaxTextFileBytes = 4u << 20;

/// Throws InputError naming the path unless it is a regular file (not a folder, FIFO, device or
/// socket: checked before it is opened, so a FIFO with no writer cannot hang the reader) of at
/// most `max_bytes`.
void checkInputFile(const std::string& path, std::uintmax_t max_bytes = kMaxTextFileBytes);

/// The whole content of a file (checked as above); throws InputError naming the path when it
/// cannot be read.
std::string readTextFile(const std::string& path, std::uintmax_t max_bytes = kMaxTextFileBytes);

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
