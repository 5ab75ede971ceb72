#pragma once
// The lab's servers for a benchmark (docs/lab.md): those of TVAC_LAB_DIR if it names a running
// scripts/lab-servers.sh folder, else a fresh broker and database in a temporary folder of their
// own, stopped when the program exits.

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "lab/lab_database.h"
#include "lab/secrets.h"

namespace tvac::benchmarks {

struct LabServers {
  std::string dir;
  std::map<std::string, std::string> env;  ///< DIR/env: ports and URLs
  lab::Secrets desk;                       ///< the lab desk's passwords (it only reads)
};

/// A bench's own identities: its MQTT user and database role, their passwords in `secrets`.
struct LabBench {
  std::string broker, database, secrets;
  lab::Secrets passwords;
};

inline const LabServers& labServers() {
  static const LabServers servers = [] {
    LabServers s;
    const char* given = std::getenv("TVAC_LAB_DIR");
    const std::string script = std::string(TVAC_SOURCE_DIR) + "/scripts/lab-servers.sh";
    if (given && std::filesystem::exists(std::string(given) + "/env")) {
      s.dir = given;
    } else {
      s.dir = (std::filesystem::temp_directory_path() / "tvac-bench-lab").string();
      if (std::system((script + " fresh '" + s.dir + "' >/dev/null").c_str()) != 0)
        throw std::runtime_error("cannot start the lab's servers in " + s.dir);
      static const std::string stop = script + " remove '" + s.dir + "' >/dev/null";
      std::atexit([] { (void)std::system(stop.c_str()); });
    }
    std::ifstream in(s.dir + "/env");
    std::string line;
    while (std::getline(in, line)) {
      const auto eq = line.find('=');
      if (eq != std::string::npos) s.env[line.substr(0, eq)] = line.substr(eq + 1);
    }
    const std::string init =
        std::string(TVAC_BENCH_EXE) + " lab init '" + s.env["TVAC_LAB_ADMIN_DATABASE"] +
        "' --reader tvac_reader --secrets '" + s.dir + "/admin-secrets.toml' >/dev/null";
    if (std::system(init.c_str()) != 0) throw std::runtime_error("lab init failed");
    s.desk = lab::loadSecrets(s.dir + "/secrets.toml");
    return s;
  }();
  return servers;
}

/// The identities of benches `ids` (scripts/lab-servers.sh bench, lab init --bench), made in
/// one call of each.
inline std::vector<LabBench> labBenches(const std::vector<std::string>& ids) {
  const auto& s = labServers();
  std::string list, flags;
  for (const auto& id : ids) {
    list += " " + id;
    flags += " --bench " + id;
  }
  const std::string script = std::string(TVAC_SOURCE_DIR) + "/scripts/lab-servers.sh";
  if (std::system((script + " bench '" + s.dir + "'" + list + " >/dev/null").c_str()) != 0)
    throw std::runtime_error("no MQTT users for the benches");
  const std::string init = std::string(TVAC_BENCH_EXE) + " lab init '" +
                           s.env.at("TVAC_LAB_ADMIN_DATABASE") + "'" + flags + " --new-secrets '" +
                           s.dir + "/benches' --secrets '" + s.dir +
                           "/admin-secrets.toml' >/dev/null";
  if (std::system(init.c_str()) != 0) throw std::runtime_error("no database roles for the benches");
  std::vector<LabBench> out;
  for (const auto& id : ids) {
    LabBench b;
    b.broker = "mqtt://" + id + "@127.0.0.1:" + s.env.at("MQTT_PORT");
    b.database =
        "postgresql://" + lab::benchRoleFor(id) + "@127.0.0.1:" + s.env.at("PG_PORT") + "/lab";
    b.secrets = s.dir + "/benches/" + id + ".toml";
    b.passwords = lab::loadSecrets(b.secrets);
    out.push_back(std::move(b));
  }
  return out;
}

/// Bench `id`'s identities.
inline LabBench labBench(const std::string& id) { return labBenches({id}).front(); }

}  // namespace tvac::benchmarks
