#include "common/args.h"

#include <charconv>
#include <cmath>
#include <iostream>

namespace tvac {

Args::Args(std::string command, std::string summary, std::vector<std::string> positionals,
           std::vector<OptionSpec> options)
    : command_(std::move(command)),
      summary_(std::move(summary)),
      positional_names_(std::move(positionals)),
      options_(std::move(options)) {}

void Args::fail(const std::string& message) const {
  throw UsageError(command_ + ": " + message + " (see '" + command_ + " --help')");
}

bool Args::parse(const std::vector<std::string>& argv) {
  for (std::size_t i = 0; i < argv.size(); ++i) {
    const std::string& a = argv[i];
    if (a == "--help" || a == "-h") {
      std::cout << help();
      return false;
    }
    if (a.size() > 2 && a.starts_with("--")) {
      std::string name = a.substr(2), value;
      bool inline_value = false;
      if (auto eq = name.find('='); eq != std::string::npos) {
        value = name.substr(eq + 1);
        name = name.substr(0, eq);
        inline_value = true;
      }
      const OptionSpec* spec = nullptr;
      for (const auto& o : options_) {
        if (o.name == name) spec = &o;
      }
      if (!spec) fail("unknown option '--" + name + "'");
      if (spec->value.empty()) {
        if (inline_value) fail("--" + name + " takes no value");
        values_[name].push_back("");
      } else {
        if (!inline_value) {
          if (i + 1 >= argv.size()) fail("--" + name + " needs a value (" + spec->value + ")");
          value = argv[++i];
        }
        values_[name].push_back(value);
      }
      continue;
    }
    positional_.push_back(a);
  }
  if (positional_.size() != positional_names_.size()) {
    std::string want;
    for (const auto& p : positional_names_) want += " " + p;
    fail("expected" + (want.empty() ? std::string(" no arguments") : want) + ", got " +
         std::to_string(positional_.size()) + " argument(s)");
  }
  return true;
}

std::optional<std::string> Args::value(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end()) return std::nullopt;
  return it->second.back();
}

std::vector<std::string> Args::values(const std::string& name) const {
  auto it = values_.find(name);
  return it == values_.end() ? std::vector<std::string>{} : it->second;
}

std::string Args::value(const std::string& name, const std::string& fallback) const {
  return value(name).value_or(fallback);
}

double Args::number(const std::string& name, double fallback) const {
  auto v = value(name);
  if (!v) return fallback;
  double out = 0.0;
  auto r = std::from_chars(v->data(), v->data() + v->size(), out);
  if (r.ec != std::errc() || r.ptr != v->data() + v->size() || !std::isfinite(out)) {
    fail("--" + name + " needs a number, got '" + *v + "'");
  }
  return out;
}

double Args::number(const std::string& name, double fallback, const Range& range) const {
  const double v = number(name, fallback);
  if (!range.contains(v)) fail("--" + name + " " + range.complaint(v));
  return v;
}

long Args::integer(const std::string& name, long fallback) const {
  auto v = value(name);
  if (!v) return fallback;
  long out = 0;
  auto r = std::from_chars(v->data(), v->data() + v->size(), out);
  if (r.ec != std::errc() || r.ptr != v->data() + v->size()) {
    fail("--" + name + " needs a whole number, got '" + *v + "'");
  }
  return out;
}

std::string Args::help() const {
  std::string s = "usage: " + command_;
  for (const auto& p : positional_names_) s += " " + p;
  if (!options_.empty()) s += " [options]";
  s += "\n\n" + summary_ + "\n";
  if (!options_.empty()) {
    s += "\noptions:\n";
    for (const auto& o : options_) {
      std::string left = "  --" + o.name + (o.value.empty() ? "" : " " + o.value);
      if (left.size() < 26)
        left += std::string(26 - left.size(), ' ');
      else
        left += "\n" + std::string(26, ' ');
      s += left + o.help + "\n";
    }
  }
  s += "  --help                  this text\n";
  return s;
}

}  // namespace tvac
