#include "lab/secrets.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "common/input_error.h"
#include "common/toml_reader.h"

namespace tvac::lab {
namespace {

std::string env(const char* name) {
  const char* v = std::getenv(name);
  return v ? v : "";
}

void checkOwnerOnly(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    throw InputError(path, 0, "", "cannot read the lab's secrets file (it does not exist?)");
  }
  if (!S_ISREG(st.st_mode)) throw InputError(path, 0, "", "the secrets file is not a file");
  if (st.st_uid != ::geteuid()) {
    throw InputError(path, 0, "",
                     "the secrets file belongs to user id " + std::to_string(st.st_uid) +
                         ", not to this user (" + std::to_string(::geteuid()) +
                         "); a password file must be its reader's own");
  }
  if ((st.st_mode & 077) != 0) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    throw InputError(path, 0, "",
                     std::string("the secrets file may be read or written by others (mode ") +
                         mode + "); refused: run 'chmod 600 " + path + "'");
  }
}

}  // namespace

Secrets loadSecrets(const std::string& given) {
  Secrets s;
  s.mqtt_password = env("TVAC_LAB_MQTT_PASSWORD");
  s.database_password = env("TVAC_LAB_DATABASE_PASSWORD");
  const std::string path = given.empty() ? env("TVAC_LAB_SECRETS") : given;
  if (path.empty()) return s;
  checkOwnerOnly(path);
  // The parser's own messages may quote what it read: here that could be a password, so only
  // the line is said.
  try {
    const auto doc = toml::Document::fromFile(path);
    const auto root = doc.root();
    root.rejectUnknownKeys({"mqtt_password", "database_password"});
    if (s.mqtt_password.empty())
      s.mqtt_password = root.optionalString("mqtt_password").value_or("");
    if (s.database_password.empty())
      s.database_password = root.optionalString("database_password").value_or("");
  } catch (const InputError& e) {
    throw InputError(path, e.line(), "",
                     "the secrets file is not what docs/lab.md describes (TOML: mqtt_password = "
                     "\"...\", database_password = \"...\", nothing else)");
  }
  return s;
}

void writeSecret(const std::string& path, const std::string& key, const std::string& value) {
  namespace fs = std::filesystem;
  std::string kept;
  if (fs::exists(path)) {
    checkOwnerOnly(path);
    std::ifstream in(path);
    std::string line;
    while (std::getline(in, line)) {
      std::size_t at = 0;
      while (at < line.size() && (line[at] == ' ' || line[at] == '\t')) ++at;
      std::size_t end = at + key.size();
      const bool same = line.compare(at, key.size(), key) == 0 && [&] {
        while (end < line.size() && (line[end] == ' ' || line[end] == '\t')) ++end;
        return end < line.size() && line[end] == '=';
      }();
      if (!same) kept += line + "\n";
    }
  } else if (const auto dir = fs::path(path).parent_path(); !dir.empty()) {
    fs::create_directories(dir);
  }
  const std::string temp = path + ".new";
  const mode_t old_mask = ::umask(077);
  {
    std::ofstream out(temp, std::ios::trunc);
    out << kept << key << " = \"" << value << "\"\n";
    out.close();
    if (!out) {
      ::umask(old_mask);
      throw InputError(path, 0, "", "cannot write the secrets file");
    }
  }
  ::umask(old_mask);
  ::chmod(temp.c_str(), 0600);
  fs::rename(temp, path);
}

}  // namespace tvac::lab
