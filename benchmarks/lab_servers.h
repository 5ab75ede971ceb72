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

#include "lab/secrets.h"

namespace tvac::benchmarks {

struct LabServers {
  std::string dir;
  std::map<std::string, std::string> env;  ///< DIR/env: ports and URLs
  lab::Secrets bench;                      ///< the benches' passwords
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
    const std::string init = std::string(TVAC_BENCH_EXE) + " lab init '" +
                             s.env["TVAC_LAB_ADMIN_DATABASE"] + "' --grant tvac_bench --secrets '" +
                             s.dir + "/admin-secrets.toml' >/dev/null";
    if (std::system(init.c_str()) != 0) throw std::runtime_error("lab init failed");
    s.bench = lab::loadSecrets(s.dir + "/secrets.toml");
    return s;
  }();
  return servers;
}

}  // namespace tvac::benchmarks
