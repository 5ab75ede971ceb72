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

/// Sets `key` (mqtt_password or database_password) to `value` in the secrets file `path`:
/// created owner-only if missing (its folder too), the key's earlier line replaced, other lines
/// kept; written to a temporary file beside it and renamed, so a crash leaves the old file or
/// the new one. A file that loadSecrets would refuse is refused here too.
void writeSecret(const std::string& path, const std::string& key, const std::string& value);

}  // namespace tvac::lab
