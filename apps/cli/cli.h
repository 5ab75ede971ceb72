#pragma once
/// The programs' command lines (tvac-bench, tvac-sim, tvac-bench-gui) on CLI11 (Debian
/// libcli11-dev): a program is a list of Commands; each declares its options and reads them back
/// as text, and its numbers through the project's one rule (common/number_rule.h). A bad value is
/// a usage error (exit 2) naming the option, the value and the range. Exit codes (docs/cli.md):
/// 0 success, 1 runtime failure, 2 usage error, 3 bad input file; a command may return others.

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/number_rule.h"

namespace CLI {
class App;
}

namespace tvac::cli {

/// A bad command line: exit 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;
inline constexpr int kExitBadInput = 3;

class Options {
 public:
  Options(CLI::App* app, std::string command) : app_(app), command_(std::move(command)) {}
  Options(const Options&) = delete;
  Options& operator=(const Options&) = delete;

  // Declaring (before parsing).
  void positional(const std::string& name, const std::string& help, bool required = true);
  void option(const std::string& name, const std::string& placeholder, const std::string& help);
  void repeatable(const std::string& name, const std::string& placeholder, const std::string& help);
  void flag(const std::string& name, const std::string& help);

  // Reading (after parsing).
  const std::string& positional(std::size_t index) const;
  bool hasPositional(std::size_t index) const;
  bool flag(const std::string& name) const;
  bool given(const std::string& name) const;
  std::optional<std::string> value(const std::string& name) const;
  std::string value(const std::string& name, const std::string& fallback) const;
  std::vector<std::string> values(const std::string& name) const;
  /// A number, or a usage error naming the option.
  double number(const std::string& name, double fallback) const;
  double number(const std::string& name, double fallback, const Range& range) const;
  long integer(const std::string& name, long fallback) const;
  /// A whole number of at least `min`.
  long integer(const std::string& name, long fallback, long min) const;

  [[noreturn]] void fail(const std::string& message) const;
  const std::string& command() const { return command_; }

 private:
  CLI::App* app_;
  std::string command_;
  std::vector<std::string> positional_names_;
  std::map<std::string, std::string> positionals_;
  std::map<std::string, std::string> single_;
  std::map<std::string, std::vector<std::string>> multi_;
  std::map<std::string, bool> flags_;
};

struct Command {
  std::vector<std::string> path;  ///< {"replay"}, {"profile", "show"}; {} for the program itself
  std::string summary;            ///< one line, for the list of commands
  std::string description;        ///< the --help text
  std::function<void(Options&)> declare;
  std::function<int(const Options&)> run;
  /// Unknown words starting with a single '-' pass on to run (Qt's -platform, ...).
  bool pass_single_dash = false;
};

struct Program {
  std::string name;     ///< "tvac-bench"
  std::string summary;  ///< the top-level --help text above the list of commands
  std::string version;  ///< printed by --version
  std::vector<Command> commands;
};

/// Parses argv, runs the command it names and maps errors to exit codes (messages on stderr).
int runProgram(const Program& program, int argc, char** argv);

}  // namespace tvac::cli
