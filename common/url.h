#pragma once
/// Server addresses as the lab's settings give them (docs/lab.md): scheme://[user[:password]@]
/// host[:port][/path][?query]. The password, if one was written, is only ever shown redacted.

#include <initializer_list>
#include <optional>
#include <string>

namespace tvac {

struct Url {
  std::string scheme, user, password, host, path, query;
  int port = 0;  ///< 0: the scheme's default
  bool has_password = false;
};

/// Parses `text`; nullopt when it is not of the form above (no scheme, no host, a port that is
/// not a number in 1..65535).
std::optional<Url> parseUrl(const std::string& text);

/// Why `text` cannot be the address of one of the lab's servers ("" if it can): its scheme is
/// none of `schemes`, or it carries a password (passwords come from the environment or the
/// secrets file, docs/lab.md). The message shows the address redacted.
std::string serverAddressProblem(const std::string& text,
                                 std::initializer_list<const char*> schemes);

/// `text` with any password replaced by "***" (URL userinfo, or a libpq "password=" keyword):
/// what every message, log line and record prints of a server address.
std::string redactedUrl(const std::string& text);

}  // namespace tvac
