#include "common/toml_reader.h"

// toml++ 3.3 asserts on some malformed input ("[\nx]") where its release build reports a parse
// error: report it here too, whatever the build type.
#define TOML_ASSERT(expr) static_cast<void>(0)
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "common/text_file.h"

namespace tvac::toml {

struct Document::Impl {
  ::toml::table root;
};

namespace {

const ::toml::table& asTable(const void* p) { return *static_cast<const ::toml::table*>(p); }

int lineOfNode(const ::toml::node& n) { return static_cast<int>(n.source().begin.line); }

std::size_t editDistance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] != b[j - 1])});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

const char* typeName(const ::toml::node& n) {
  switch (n.type()) {
    case ::toml::node_type::string:
      return "a string";
    case ::toml::node_type::integer:
      return "an integer";
    case ::toml::node_type::floating_point:
      return "a number";
    case ::toml::node_type::boolean:
      return "a boolean";
    case ::toml::node_type::array:
      return "an array";
    case ::toml::node_type::table:
      return "a table";
    default:
      return "a date or time";
  }
}

}  // namespace

Document::Document(std::unique_ptr<Impl> impl, std::string name)
    : impl_(std::move(impl)), name_(std::move(name)) {}
Document::Document(Document&&) noexcept = default;
Document& Document::operator=(Document&&) noexcept = default;
Document::~Document() = default;

Document Document::fromFile(const std::string& path) {
  return fromString(readTextFile(path), path);
}

namespace {

// TOML allows other than ASCII only inside strings and comments. toml++ 3.3 classifies such a
// byte outside them through a table that reaches an "unreachable" point for some code points
// ("a = \xd0\xbf9.0"): undefined behaviour, so it never sees them. Returns the line of the first
// such byte, or 0.
int nonAsciiOutsideStrings(std::string_view t) {
  int line = 1;
  std::size_t i = 0;
  auto ends = [&](std::string_view closing) { return t.substr(i, closing.size()) == closing; };
  while (i < t.size()) {
    const char c = t[i];
    if (c == '\n') {
      ++line;
      ++i;
    } else if (c == '#') {
      while (i < t.size() && t[i] != '\n') ++i;
    } else if (c == '"' || c == '\'') {
      const bool basic = c == '"';
      const std::string_view closing =
          ends(basic ? "\"\"\"" : "'''") ? (basic ? "\"\"\"" : "'''") : (basic ? "\"" : "'");
      const bool multi = closing.size() == 3;
      i += closing.size();
      while (i < t.size() && !ends(closing)) {
        if (t[i] == '\n') {
          if (!multi) break;  // an unterminated string: toml++ says so
          ++line;
        }
        i += basic && t[i] == '\\' ? 2 : 1;
      }
      if (i < t.size() && ends(closing)) i += closing.size();
    } else if (static_cast<unsigned char>(c) >= 0x80) {
      return line;
    } else {
      ++i;
    }
  }
  return 0;
}

}  // namespace

Document Document::fromString(std::string_view text, std::string name) {
  if (const int line = nonAsciiOutsideStrings(text)) {
    throw InputError(name, line, "",
                     "not valid TOML: a character other than ASCII outside a string or comment "
                     "(names and values with such characters go in quotes)");
  }
  auto impl = std::make_unique<Impl>();
  try {
    impl->root = ::toml::parse(text, name);
  } catch (const ::toml::parse_error& e) {
    throw InputError(name, static_cast<int>(e.source().begin.line), "",
                     "not valid TOML: " + std::string(e.description()));
  }
  return Document(std::move(impl), std::move(name));
}

Table Document::root() const { return Table(this, &impl_->root, ""); }

std::string Table::field(std::string_view key) const {
  return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
}

int Table::line() const { return lineOfNode(asTable(node_)); }

bool Table::has(std::string_view key) const { return asTable(node_).contains(key); }

int Table::lineOf(std::string_view key) const {
  const auto* n = asTable(node_).get(key);
  return n ? lineOfNode(*n) : line();
}

void Table::fail(std::string_view key, const std::string& message) const {
  throw InputError(doc_->name(), key.empty() ? line() : lineOf(key),
                   key.empty() ? path_ : field(key), message);
}

std::optional<double> Table::optionalNumber(std::string_view key) const {
  const auto* n = asTable(node_).get(key);
  if (!n) return std::nullopt;
  if (n->is_integer()) return static_cast<double>(n->as_integer()->get());
  if (n->is_floating_point()) {
    const double v = n->as_floating_point()->get();
    if (!std::isfinite(v))
      fail(key, "must be a finite number, got " + std::string(v > 0   ? "inf"
                                                              : v < 0 ? "-inf"
                                                                      : "nan"));
    return v;
  }
  fail(key, std::string("must be a number, got ") + typeName(*n));
}

std::optional<double> Table::optionalNumber(std::string_view key, const Range& range) const {
  const auto v = optionalNumber(key);
  if (v && !range.contains(*v)) fail(key, range.complaint(*v));
  return v;
}

double Table::number(std::string_view key, const Range& range) const {
  const double v = number(key);
  if (!range.contains(v)) fail(key, range.complaint(v));
  return v;
}

std::optional<long> Table::optionalInteger(std::string_view key, const Range& range) const {
  const auto v = optionalNumber(key, range);
  if (!v) return std::nullopt;
  if (*v != std::floor(*v))
    fail(key, "must be a whole number " + range.text() + ", got " + std::to_string(*v));
  return static_cast<long>(*v);
}

double Table::number(std::string_view key) const {
  auto v = optionalNumber(key);
  if (!v) fail(key, "is required (a number) but missing");
  return *v;
}

std::optional<std::string> Table::optionalString(std::string_view key) const {
  const auto* n = asTable(node_).get(key);
  if (!n) return std::nullopt;
  if (!n->is_string()) fail(key, std::string("must be a string, got ") + typeName(*n));
  return n->as_string()->get();
}

std::string Table::string(std::string_view key) const {
  auto v = optionalString(key);
  if (!v) fail(key, "is required (a string) but missing");
  return *v;
}

std::optional<bool> Table::optionalBool(std::string_view key) const {
  const auto* n = asTable(node_).get(key);
  if (!n) return std::nullopt;
  if (!n->is_boolean()) fail(key, std::string("must be true or false, got ") + typeName(*n));
  return n->as_boolean()->get();
}

std::vector<std::string> Table::stringArray(std::string_view key) const {
  const auto* n = asTable(node_).get(key);
  if (!n) fail(key, "is required (an array of strings) but missing");
  const auto* arr = n->as_array();
  if (!arr) fail(key, std::string("must be an array of strings, got ") + typeName(*n));
  std::vector<std::string> out;
  for (const auto& item : *arr) {
    if (!item.is_string()) fail(key, "must contain only strings");
    out.push_back(item.as_string()->get());
  }
  return out;
}

std::vector<double> Table::numberArray(std::string_view key, const Range& range) const {
  const auto* n = asTable(node_).get(key);
  if (!n) fail(key, "is required (an array of numbers) but missing");
  const auto* arr = n->as_array();
  if (!arr) fail(key, std::string("must be an array of numbers, got ") + typeName(*n));
  std::vector<double> out;
  for (const auto& item : *arr) {
    double v = 0.0;
    if (item.is_integer()) {
      v = static_cast<double>(item.as_integer()->get());
    } else if (item.is_floating_point()) {
      v = item.as_floating_point()->get();
    } else {
      fail(key, "must contain only numbers, got " + std::string(typeName(item)));
    }
    if (!std::isfinite(v)) fail(key, "must contain only finite numbers");
    if (!range.contains(v))
      fail(key, "item " + std::to_string(out.size() + 1) + ": " + range.complaint(v));
    out.push_back(v);
  }
  return out;
}

std::optional<Table> Table::optionalTable(std::string_view key) const {
  const auto* n = asTable(node_).get(key);
  if (!n) return std::nullopt;
  if (!n->is_table()) fail(key, std::string("must be a table, got ") + typeName(*n));
  return Table(doc_, n->as_table(), field(key));
}

Table Table::table(std::string_view key) const {
  auto t = optionalTable(key);
  if (!t) fail(key, "is required (a [" + field(key) + "] table) but missing");
  return *t;
}

std::vector<Table> Table::tableArray(std::string_view key) const {
  std::vector<Table> out;
  const auto* n = asTable(node_).get(key);
  if (!n) return out;
  const auto* arr = n->as_array();
  if (!arr || !arr->is_array_of_tables()) {
    fail(key, "must be an array of tables, written [[" + field(key) + "]]");
  }
  int index = 1;
  for (const auto& item : *arr) {
    out.push_back(Table(doc_, item.as_table(), field(key) + "[" + std::to_string(index++) + "]"));
  }
  return out;
}

void Table::rejectUnknownKeys(const std::vector<std::string_view>& known) const {
  for (const auto& [k, v] : asTable(node_)) {
    const std::string_view key = k.str();
    if (std::find(known.begin(), known.end(), key) != known.end()) continue;
    std::string_view best;
    std::size_t best_d = 4;
    for (auto candidate : known) {
      const auto d = editDistance(key, candidate);
      if (d < best_d) {
        best_d = d;
        best = candidate;
      }
    }
    std::string message = "unknown field";
    if (!best.empty())
      message += "; did you mean '" + std::string(best) + "'?";
    else {
      message += "; known fields here:";
      for (auto candidate : known) message += " " + std::string(candidate);
    }
    throw InputError(doc_->name(), lineOfNode(v), field(key), message);
  }
}

std::string quote(std::string_view s) {
  std::ostringstream out;
  out << ::toml::value<std::string>(std::string(s));
  return out.str();
}

}  // namespace tvac::toml
