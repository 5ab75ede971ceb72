#include "drivers/instrument.h"

#include <algorithm>
#include <cstdio>

namespace tvac::drivers {

std::string quoted(std::string_view bytes) {
  std::string out = "'";
  std::size_t n = 0;
  for (const char ch : bytes) {
    if (++n > 80) {
      out += "...";
      break;
    }
    const auto c = static_cast<unsigned char>(ch);
    if (c >= 0x20 && c < 0x7F && c != '\\') {
      out += ch;
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02X", c);
      out += buf;
    }
  }
  return out + "'";
}

std::string Identity::text() const {
  std::string s = vendor + " " + model;
  if (!serial.empty()) s += ", serial " + serial;
  if (!firmware.empty()) s += ", firmware " + firmware;
  return s;
}

const char* lifecycleName(LifecycleState s) {
  switch (s) {
    case LifecycleState::kUnconfigured:
      return "unconfigured";
    case LifecycleState::kInactive:
      return "inactive";
    case LifecycleState::kActive:
      return "active";
    case LifecycleState::kError:
      return "error";
  }
  return "?";
}

void Instrument::noteError(const Error& e) {
  switch (e.code) {
    case ErrorCode::kTimeout:
      ++counters_.timeouts;
      suspect_ = true;  // its reply may still come, and be taken for the next one's
      break;
    case ErrorCode::kBadFrame:
      ++counters_.bad_replies;
      suspect_ = true;
      break;
    case ErrorCode::kDevice:
      ++counters_.device_errors;
      break;
    case ErrorCode::kHangUp:
    case ErrorCode::kIo:
    case ErrorCode::kClosed:
      if (e.code == ErrorCode::kHangUp) ++counters_.hangups;
      transport_->close();
      if (state_ == LifecycleState::kActive) was_active_ = true;
      state_ = LifecycleState::kError;
      break;
  }
}

Result<std::string> Instrument::exchangeLine(LineReader& lines, std::string_view command,
                                             Millis timeout) {
  ++counters_.requests;
  if (!command.empty()) {
    if (auto w = writeText(*transport_, command, timeout); !w) {
      noteError(w.error());
      return w.error();
    }
  }
  auto line = lines.readLine(*transport_, timeout);
  if (!line) noteError(line.error());
  return line;
}

Result<std::string> Instrument::clearLine(Millis window,
                                          const std::function<bool(std::string_view)>& complete) {
  std::string late;
  if (late_reply_pending_) {
    late_reply_pending_ = false;
    // A late reply is still worth waiting for: once it is in, the line is in step again.
    const auto deadline = std::chrono::steady_clock::now() + window;
    while (!complete(late)) {
      const auto left =
          std::chrono::duration_cast<Millis>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) break;
      std::uint8_t buf[256];
      auto r = transport_->read(buf, left);
      if (!r) {
        if (r.error().code == ErrorCode::kTimeout) break;
        return r.error();
      }
      late.append(reinterpret_cast<const char*>(buf), *r);
    }
    if (!late.empty()) ++counters_.late_replies;
  }
  // What else is waiting nobody asked for: read it away (kept for the caller to judge, up to
  // 4 KiB), then let the transport drop whatever is still in its buffers.
  std::string waiting;
  for (;;) {
    std::uint8_t buf[256];
    auto r = transport_->read(buf, Millis(0));
    if (!r) {
      if (r.error().code == ErrorCode::kTimeout) break;
      return r.error();
    }
    if (waiting.size() < 4096) waiting.append(reinterpret_cast<const char*>(buf), *r);
  }
  if (auto f = transport_->flush(); !f) return f.error();
  if (!waiting.empty()) suspect_ = true;  // something came that nobody asked for
  return waiting;
}

Result<void> Instrument::drainUntilQuiet(Millis quiet, Millis limit) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  for (;;) {
    const auto left =
        std::chrono::duration_cast<Millis>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return {};
    std::uint8_t buf[256];
    auto r = transport_->read(buf, std::min(quiet, left));
    if (!r) {
      if (r.error().code == ErrorCode::kTimeout) return {};  // quiet
      noteError(r.error());
      return r.error();
    }
    ++counters_.foreign_lines;
  }
}

Result<std::string> Instrument::query(LineReader& lines, std::string_view command, Millis timeout,
                                      const ReplyShape& shape, std::string_view what) {
  if (!command.empty()) {
    auto waiting = clearLine(timeout, [](std::string_view b) { return b.find('\n') != b.npos; });
    if (!waiting) {
      noteError(waiting.error());
      return waiting.error();
    }
    // Whole lines that were waiting came unasked (a stream, a reply to nobody).
    counters_.foreign_lines +=
        static_cast<std::uint64_t>(std::count(waiting->begin(), waiting->end(), '\n'));
    lines.clear();
    ++counters_.requests;
    if (auto w = writeText(*transport_, command, timeout); !w) {
      noteError(w.error());
      return w.error();
    }
  }
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  std::string foreign;
  for (int skipped = 0;;) {
    const auto left = std::max(
        Millis(0), std::chrono::duration_cast<Millis>(deadline - std::chrono::steady_clock::now()));
    auto line = lines.readLine(*transport_, left);
    if (!line) {
      if (line.error().code == ErrorCode::kTimeout) expectLateReply();
      Error e = line.error();
      if (e.code == ErrorCode::kTimeout && skipped > 0) {
        e = makeError(ErrorCode::kBadFrame, connection() + ": " + std::string(what) + " answered " +
                                                quoted(foreign) + ", not its reply");
      }
      noteError(e);
      return e;
    }
    if (shape(*line)) {
      // A second reply right behind this one: which of them answers the request?
      if (lines.more(*transport_)) suspect_ = true;
      return line;
    }
    ++counters_.foreign_lines;
    suspect_ = true;
    foreign = *line;
    if (++skipped > kMaxForeignLines) {
      Error e =
          makeError(ErrorCode::kBadFrame, connection() + ": " + std::string(what) + " answered " +
                                              quoted(foreign) + ", not its reply");
      noteError(e);
      return e;
    }
  }
}

Result<void> Instrument::send(std::string_view command, Millis timeout) {
  auto w = writeText(*transport_, command, timeout);
  if (!w) noteError(w.error());
  return w;
}

Result<Identity> Instrument::configure() {
  if (auto r = transport_->open(); !r) {
    noteError(r.error());
    return r.error();
  }
  auto id = onConfigure();
  if (!id) {
    if (state_ != LifecycleState::kError) {
      // The device answered, but not as this driver expects: not usable.
      transport_->close();
      state_ = LifecycleState::kError;
    }
    return id;
  }
  identity_ = *id;
  state_ = LifecycleState::kInactive;
  return id;
}

Result<void> Instrument::activate() {
  if (state_ != LifecycleState::kInactive) {
    return makeError(ErrorCode::kClosed, connection() +
                                             ": activate needs a configured instrument (state " +
                                             lifecycleName(state_) + ")");
  }
  auto r = onActivate();
  if (!r) return r;
  state_ = LifecycleState::kActive;
  return {};
}

Result<void> Instrument::deactivate() {
  if (state_ != LifecycleState::kActive) return {};
  auto r = onDeactivate();
  if (!r) return r;
  state_ = LifecycleState::kInactive;
  was_active_ = false;
  return {};
}

Result<Identity> Instrument::reconnect() {
  const bool reactivate = was_active_ || state_ == LifecycleState::kActive;
  transport_->close();
  state_ = LifecycleState::kUnconfigured;
  auto id = configure();
  if (!id) return id;
  ++counters_.reconnects;
  if (reactivate) {
    if (auto a = activate(); !a) return a.error();
  }
  was_active_ = false;
  return id;
}

}  // namespace tvac::drivers
