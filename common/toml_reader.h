#pragma once
/// A thin layer over toml++ that turns every problem into an InputError naming file, line and
/// field (a dotted path such as "segment[3].duration_s"), and rejects unknown keys so that a typo
/// is an error rather than a silently ignored setting. toml++ stays out of this header.

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/input_error.h"
#include "common/number_rule.h"

namespace tvac::toml {

class Document;

/// A view of one TOML table inside a Document, with its dotted path for messages.
class Table {
 public:
  const std::string& path() const { return path_; }
  int line() const;
  bool has(std::string_view key) const;

  /// Numbers are finite (TOML's nan and inf are refused here, naming the field).
  double number(std::string_view key) const;
  std::optional<double> optionalNumber(std::string_view key) const;
  /// ... and within `range` (a message with the value, the range and its unit).
  double number(std::string_view key, const Range& range) const;
  std::optional<double> optionalNumber(std::string_view key, const Range& range) const;
  /// A whole number within `range`.
  std::optional<long> optionalInteger(std::string_view key, const Range& range) const;
  std::string string(std::string_view key) const;
  std::optional<std::string> optionalString(std::string_view key) const;
  std::optional<bool> optionalBool(std::string_view key) const;
  /// A string array such as ["heater", "mainboard"].
  std::vector<std::string> stringArray(std::string_view key) const;
  /// An array of finite numbers, each within `range` (integers taken as numbers).
  std::vector<double> numberArray(std::string_view key, const Range& range) const;

  std::optional<Table> optionalTable(std::string_view key) const;
  Table table(std::string_view key) const;
  /// An array of tables ([[key]]); empty when absent.
  std::vector<Table> tableArray(std::string_view key) const;

  /// Line of a key (or of the table when the key is absent).
  int lineOf(std::string_view key) const;
  /// Throws for any key not in `known`, naming the closest known key.
  void rejectUnknownKeys(const std::vector<std::string_view>& known) const;

  /// Throws an InputError about `key` in this table.
  [[noreturn]] void fail(std::string_view key, const std::string& message) const;

 private:
  friend class Document;
  Table(const Document* doc, const void* node, std::string path)
      : doc_(doc), node_(node), path_(std::move(path)) {}
  std::string field(std::string_view key) const;

  const Document* doc_;
  const void* node_;  // toml::table*
  std::string path_;
};

/// A parsed TOML file. Parse errors throw InputError with the parser's line and reason.
class Document {
 public:
  /// Reads and parses a file; a missing or unreadable file throws InputError.
  static Document fromFile(const std::string& path);
  /// Parses text; `name` stands for the file in messages (e.g. "builtin:test1").
  static Document fromString(std::string_view text, std::string name);

  Document(Document&&) noexcept;
  Document& operator=(Document&&) noexcept;
  ~Document();

  Table root() const;
  const std::string& name() const { return name_; }

 private:
  struct Impl;
  Document(std::unique_ptr<Impl> impl, std::string name);
  std::unique_ptr<Impl> impl_;
  std::string name_;
};

/// Quotes a string for TOML output.
std::string quote(std::string_view s);

}  // namespace tvac::toml
