#include "drivers/transport/line_reader.h"

namespace tvac::drivers {

Result<std::string> LineReader::readLine(Transport& t, Millis timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    if (const auto nl = buffer_.find('\n'); nl != std::string::npos) {
      std::string line = buffer_.substr(0, nl);
      buffer_.erase(0, nl + 1);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      return line;
    }
    if (buffer_.size() > max_line_) {
      buffer_.clear();
      return makeError(ErrorCode::kBadFrame,
                       t.name() + ": reply longer than " + std::to_string(max_line_) + " bytes");
    }
    const auto left =
        std::chrono::duration_cast<Millis>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      return makeError(ErrorCode::kTimeout, t.name() + ": no complete reply within " +
                                                std::to_string(timeout.count()) + " ms" +
                                                (buffer_.empty() ? "" : " (got part of one)"));
    }
    std::uint8_t chunk[256];
    auto r = t.read(chunk, left);
    if (!r) {
      if (r.error().code == ErrorCode::kTimeout && !buffer_.empty()) {
        return makeError(ErrorCode::kTimeout, t.name() + ": reply incomplete after " +
                                                  std::to_string(timeout.count()) + " ms");
      }
      return r.error();
    }
    buffer_.append(reinterpret_cast<const char*>(chunk), *r);
  }
}

bool LineReader::more(Transport& t) {
  std::uint8_t chunk[256];
  while (buffer_.size() <= max_line_) {
    auto r = t.read(chunk, Millis(0));
    if (!r) break;
    buffer_.append(reinterpret_cast<const char*>(chunk), *r);
  }
  return !buffer_.empty();
}

}  // namespace tvac::drivers
