#pragma once
/// Line framing for the ASCII instruments on any transport: reads up to LF (CR LF or LF), keeps
/// the rest for the next line, and holds at most `max_line` bytes (a longer line is a bad frame,
/// not a memory leak).

#include <string>

#include "drivers/transport/transport.h"

namespace tvac::drivers {

class LineReader {
 public:
  explicit LineReader(std::size_t max_line = 512) : max_line_(max_line) {}

  /// The next line without its CR LF, waiting up to `timeout` in all.
  Result<std::string> readLine(Transport& t, Millis timeout);
  /// Forgets buffered bytes (after a flush or reconnect).
  void clear() { buffer_.clear(); }
  /// Takes what the line has right now (no wait) into the buffer; true when anything is buffered:
  /// bytes right behind a reply are a second reply to one request.
  bool more(Transport& t);

 private:
  std::size_t max_line_;
  std::string buffer_;
};

}  // namespace tvac::drivers
