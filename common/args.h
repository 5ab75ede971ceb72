#pragma once
/// A small command-line parser for the tvac-bench subcommands: --name VALUE or --name=VALUE,
/// flags, positionals, and a generated --help. Misuse throws UsageError (exit code 2).

#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/number_rule.h"

namespace tvac {

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct OptionSpec {
  std::string name;   ///< without the dashes
  std::string value;  ///< placeholder such as "FILE"; empty for a flag
  std::string help;
};

class Args {
 public:
  /// `command` is e.g. "tvac-bench replay"; `positionals` names them for the usage line.
  Args(std::string command, std::string summary, std::vector<std::string> positionals,
       std::vector<OptionSpec> options);

  /// Parses; returns false when --help was asked (the help is then printed to stdout).
  bool parse(const std::vector<std::string>& argv);

  const std::vector<std::string>& positional() const { return positional_; }
  bool flag(const std::string& name) const { return values_.count(name) > 0; }
  /// The last value given for an option (options may repeat).
  std::optional<std::string> value(const std::string& name) const;
  /// Every value given for an option, in order.
  std::vector<std::string> values(const std::string& name) const;
  std::string value(const std::string& name, const std::string& fallback) const;
  double number(const std::string& name, double fallback) const;
  /// A number within `range` (a usage error naming the option, the range and its unit).
  double number(const std::string& name, double fallback, const Range& range) const;
  long integer(const std::string& name, long fallback) const;

  std::string help() const;
  [[noreturn]] void fail(const std::string& message) const;

 private:
  std::string command_, summary_;
  std::vector<std::string> positional_names_;
  std::vector<OptionSpec> options_;
  std::vector<std::string> positional_;
  std::map<std::string, std::vector<std::string>> values_;
};

}  // namespace tvac
