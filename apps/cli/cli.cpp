#include "apps/cli/cli.h"

#include <CLI/CLI.hpp>
#include <charconv>
#include <cmath>
#include <iostream>
#include <sstream>

#include "common/input_error.h"

namespace tvac::cli {

void Options::positional(const std::string& name, const std::string& help, bool required) {
  positional_names_.push_back(name);
  auto* o = app_->add_option(name, positionals_[name], help);
  if (required) o->required();
}

void Options::option(const std::string& name, const std::string& placeholder,
                     const std::string& help) {
  app_->add_option("--" + name, single_[name], help)->type_name(placeholder);
}

void Options::repeatable(const std::string& name, const std::string& placeholder,
                         const std::string& help) {
  app_->add_option("--" + name, multi_[name], help + " (repeatable)")
      ->type_name(placeholder)
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
}

void Options::flag(const std::string& name, const std::string& help) {
  app_->add_flag("--" + name, flags_[name], help);
}

const std::string& Options::positional(std::size_t index) const {
  return positionals_.at(positional_names_.at(index));
}

bool Options::hasPositional(std::size_t index) const {
  return index < positional_names_.size() && !positional(index).empty();
}

bool Options::flag(const std::string& name) const {
  const auto it = flags_.find(name);
  return it != flags_.end() && it->second;
}

bool Options::given(const std::string& name) const { return app_->count("--" + name) > 0; }

std::optional<std::string> Options::value(const std::string& name) const {
  if (!given(name)) return std::nullopt;
  if (const auto it = single_.find(name); it != single_.end()) return it->second;
  if (const auto it = multi_.find(name); it != multi_.end() && !it->second.empty())
    return it->second.back();
  return std::nullopt;
}

std::string Options::value(const std::string& name, const std::string& fallback) const {
  return value(name).value_or(fallback);
}

std::vector<std::string> Options::values(const std::string& name) const {
  const auto it = multi_.find(name);
  return it == multi_.end() ? std::vector<std::string>{} : it->second;
}

double Options::number(const std::string& name, double fallback) const {
  const auto v = value(name);
  if (!v) return fallback;
  double out = 0.0;
  const auto r = std::from_chars(v->data(), v->data() + v->size(), out);
  if (r.ec != std::errc() || r.ptr != v->data() + v->size() || !std::isfinite(out)) {
    fail("--" + name + " needs a number, got '" + *v + "'");
  }
  return out;
}

double Options::number(const std::string& name, double fallback, const Range& range) const {
  const double v = number(name, fallback);
  if (!range.contains(v)) fail("--" + name + " " + range.complaint(v));
  return v;
}

long Options::integer(const std::string& name, long fallback) const {
  const auto v = value(name);
  if (!v) return fallback;
  long out = 0;
  const auto r = std::from_chars(v->data(), v->data() + v->size(), out);
  if (r.ec != std::errc() || r.ptr != v->data() + v->size()) {
    fail("--" + name + " needs a whole number, got '" + *v + "'");
  }
  return out;
}

long Options::integer(const std::string& name, long fallback, long min) const {
  const long v = integer(name, fallback);
  if (v < min)
    fail("--" + name + " must be at least " + std::to_string(min) + ", got " + std::to_string(v));
  return v;
}

void Options::fail(const std::string& message) const {
  throw UsageError(command_ + ": " + message + " (see '" + command_ + " --help')");
}

namespace {

std::string fullName(const CLI::App* app) {
  std::vector<std::string> words;
  for (const CLI::App* a = app; a != nullptr; a = a->get_parent()) words.push_back(a->get_name());
  std::string out;
  for (auto it = words.rbegin(); it != words.rend(); ++it) out += (out.empty() ? "" : " ") + *it;
  return out;
}

/// CLI11's help with the usage line first, and each command's one-line summary in the lists.
class HelpFormatter : public CLI::Formatter {
 public:
  std::map<const CLI::App*, std::string> summaries;

  std::string make_help(const CLI::App* app, std::string name,
                        CLI::AppFormatMode mode) const override {
    if (mode != CLI::AppFormatMode::Normal) return CLI::Formatter::make_help(app, name, mode);
    std::string out = make_usage(app, name);
    if (!app->get_description().empty()) out += "\n" + app->get_description() + "\n";
    out += make_positionals(app) + make_groups(app, mode) + make_subcommands(app, mode);
    if (!app->get_subcommands({}).empty()) {
      out += "\n'" + fullName(app) + " COMMAND --help' describes each command.\n";
    }
    return out;
  }

  std::string make_subcommand(const CLI::App* sub) const override {
    const auto it = summaries.find(sub);
    std::ostringstream out;
    CLI::detail::format_help(out, sub->get_name(),
                             it == summaries.end() ? sub->get_description() : it->second,
                             get_column_width());
    return out.str();
  }
};

/// The command the parse ended in: the deepest subcommand parsed.
CLI::App* deepest(CLI::App* app) {
  for (;;) {
    const auto subs = app->get_subcommands();
    if (subs.empty()) return app;
    app = subs.front();
  }
}

std::string seeHelp(const CLI::App* app) { return " (see '" + fullName(app) + " --help')"; }

}  // namespace

int runProgram(const Program& program, int argc, char** argv) {
  CLI::App app(program.summary, program.name);
  auto formatter = std::make_shared<HelpFormatter>();
  formatter->label("Usage", "usage");
  formatter->label("OPTIONS", "options");
  formatter->label("SUBCOMMAND", "COMMAND");
  formatter->label("SUBCOMMANDS", "COMMAND");
  formatter->label("Subcommands", "commands");
  formatter->label("Positionals", "arguments");
  formatter->label("Options", "options");
  formatter->label("REQUIRED", "");
  formatter->label("TEXT", "");
  formatter->column_width(34);
  app.formatter(formatter);
  app.option_defaults()->group("options");
  app.set_help_flag("-h,--help", "print this help and exit");
  app.set_version_flag("--version", program.name + " " + program.version, "print the version");
  app.allow_extras();

  struct Leaf {
    const Command* command;
    std::unique_ptr<Options> options;
  };
  std::map<const CLI::App*, Leaf> leaves;
  std::map<std::vector<std::string>, CLI::App*> apps{{{}, &app}};
  for (const auto& command : program.commands) {
    CLI::App* at = &app;
    std::vector<std::string> path;
    for (const auto& word : command.path) {
      path.push_back(word);
      auto& slot = apps[path];
      if (slot == nullptr) {
        slot = at->add_subcommand(word, "");
        slot->group("commands");
        slot->option_defaults()->group("options");
        slot->allow_extras();
        slot->formatter(formatter);
        slot->set_help_flag("-h,--help", "print this help and exit");
      }
      at = slot;
    }
    at->description(command.description);
    formatter->summaries[at] = command.summary;
    if (!command.run) continue;  // a group: its summary and description only
    auto options = std::make_unique<Options>(at, fullName(at));
    if (command.declare) command.declare(*options);
    leaves[at] = Leaf{&command, std::move(options)};
  }

  CLI::App* ran = &app;
  try {
    try {
      app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
      if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);
      ran = deepest(&app);
      throw UsageError(fullName(ran) + ": " + e.what() + seeHelp(ran));
    }
    ran = deepest(&app);
    const auto rest = ran->remaining(false);
    const auto leaf = leaves.find(ran);
    if (leaf == leaves.end()) {  // the program or a group, without a command
      if (!rest.empty() && !rest.front().starts_with("-")) {
        throw UsageError(fullName(ran) + ": unknown command '" + rest.front() + "'" + seeHelp(ran));
      }
      if (!rest.empty()) {
        throw UsageError(fullName(ran) + ": unknown option '" + rest.front() + "'" + seeHelp(ran));
      }
      std::cerr << ran->help(ran->get_parent() ? fullName(ran->get_parent()) : "");
      return kExitUsage;
    }
    const Command& command = *leaf->second.command;
    for (const auto& word : rest) {
      if (word.starts_with("--")) {
        throw UsageError(fullName(ran) + ": unknown option '" + word.substr(0, word.find('=')) +
                         "'" + seeHelp(ran));
      }
    }
    if (!command.pass_single_dash && !rest.empty()) {
      throw UsageError(fullName(ran) + ": unexpected argument '" + rest.front() + "'" +
                       seeHelp(ran));
    }
    return command.run(*leaf->second.options);
  } catch (const UsageError& e) {
    std::cerr << e.what() << "\n";
    return kExitUsage;
  } catch (const InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::invalid_argument& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitFailure;
  }
}

}  // namespace tvac::cli
