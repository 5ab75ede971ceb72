#include "drivers/instrument.h"

namespace tvac::drivers {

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
      break;
    case ErrorCode::kBadFrame:
      ++counters_.bad_replies;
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
