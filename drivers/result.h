#pragma once
/// Errors at the hardware boundary are values (STYLE.md): a small error enum and a message that
/// names the port or device and what would fix it.

#include <string>
#include <utility>
#include <variant>

namespace tvac::drivers {

enum class ErrorCode {
  kTimeout,   ///< nothing (or not enough) arrived in time
  kIo,        ///< the operating system refused (open, read, write, ioctl)
  kHangUp,    ///< the other end went away (cable pulled, simulator stopped)
  kBadFrame,  ///< bytes arrived but do not form a valid reply
  kDevice,    ///< the device answered with an error (NAK, Modbus exception, NA:...)
  kClosed,    ///< the transport is not open
};

const char* errorCodeName(ErrorCode code);

struct Error {
  ErrorCode code;
  std::string message;
};

/// Either a value or an Error. Result<void> carries only the error.
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}      // NOLINT: implicit by design
  Result(Error error) : v_(std::move(error)) {}  // NOLINT

  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }
  const T& value() const& { return std::get<0>(v_); }
  T& value() & { return std::get<0>(v_); }
  T&& value() && { return std::get<0>(std::move(v_)); }
  const T& operator*() const& { return value(); }
  const T* operator->() const { return &value(); }
  const Error& error() const { return std::get<1>(v_); }

 private:
  std::variant<T, Error> v_;
};

template <>
class [[nodiscard]] Result<void> {
 public:
  Result() = default;
  Result(Error error) : error_(std::move(error)), ok_(false) {}  // NOLINT
  bool ok() const { return ok_; }
  explicit operator bool() const { return ok_; }
  const Error& error() const { return error_; }

 private:
  Error error_{ErrorCode::kIo, ""};
  bool ok_ = true;
};

inline Error makeError(ErrorCode code, std::string message) {
  return Error{code, std::move(message)};
}

}  // namespace tvac::drivers
