#pragma once
/// The lab's passwords (docs/lab.md, "Security"): from the environment or from a file that only
/// its owner may read, never from a campaign file. Nothing here prints a password.

#include <string>

namespace tvac::lab {

struct Secrets {
  std::string mqtt_password;
  std::string database_password;
};

/// The environment's TVAC_LAB_MQTT_PASSWORD and TVAC_LAB_DATABASE_PASSWORD, and what the file
/// `path` (a TOML file with mqtt_password and/or database_password; empty: the file named by
/// TVAC_LAB_SECRETS, if any) gives where the environment is silent. A file that is not a regular
/// file, belongs to another user, or may be read or written by its group or others is refused
/// (InputError naming it, the reason and the fix).
Secrets loadSecrets(const std::string& path);

}  // namespace tvac::lab
