#pragma once
/// The error every file reader throws for bad input: it names the file, the line and the field,
/// and says what is wrong, so that a user can fix the file without reading code.

#include <sstream>
#include <stdexcept>
#include <string>

namespace tvac {

class InputError : public std::runtime_error {
 public:
  /// line 0 means "no particular line"; field may be empty.
  InputError(std::string file, int line, std::string field, const std::string& message)
      : std::runtime_error(format(file, line, field, message)),
        file_(std::move(file)),
        line_(line),
        field_(std::move(field)) {}

  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& field() const { return field_; }

 private:
  static std::string format(const std::string& file, int line, const std::string& field,
                            const std::string& message) {
    // A stream rather than operator+ chains: g++ 12 warns falsely (-Wrestrict) on the latter.
    std::ostringstream s;
    s << file;
    if (line > 0) s << ':' << line;
    s << ": ";
    if (!field.empty()) s << '\'' << field << "': ";
    s << message;
    return s.str();
  }

  std::string file_;
  int line_;
  std::string field_;
};

}  // namespace tvac
