#pragma once
// Runs a shell command as a user would, capturing what it prints (stdout and stderr) and how it
// exits.

#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace tvac::testing {

struct CommandResult {
  int code = -1;       ///< the exit status, or -1 if it did not exit normally
  std::string output;  ///< stdout and stderr together
};

inline CommandResult runCommand(const std::string& command) {
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  CommandResult r;
  if (!p) return r;
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace tvac::testing
