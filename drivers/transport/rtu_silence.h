#pragma once
/// Modbus RTU's silent interval, kept on the transport: frames are separated by at least 3.5
/// character times of silence (Modbus over serial line V1.02, 2.5.1.1: 11 bits a character, so
/// 4.01 ms at 9600 baud; a fixed 1.75 ms above 19200 baud). A write waits until that long has
/// passed since the last byte read or written; a slave that sees a new request sooner may take
/// it for the tail of the frame before and drop both.
///
/// Thread contract: as any transport, one thread at a time.

#include <chrono>
#include <functional>
#include <memory>

#include "drivers/transport/transport.h"

namespace tvac::drivers {

/// The silent interval for a baud rate.
std::chrono::nanoseconds rtuSilence(int baud);

/// Time for the silence: the real steady clock by default; tests pass their own.
struct SilenceClock {
  std::function<std::chrono::steady_clock::time_point()> now;
  std::function<void(std::chrono::nanoseconds)> sleep;
  static SilenceClock real();
};

class RtuSilenceTransport final : public Transport {
 public:
  RtuSilenceTransport(std::unique_ptr<Transport> inner, int baud,
                      SilenceClock clock = SilenceClock::real());

  Result<void> open() override;
  void close() override { inner_->close(); }
  bool isOpen() const override { return inner_->isOpen(); }
  Result<std::size_t> read(std::span<std::uint8_t> buffer, Millis timeout) override;
  Result<void> write(std::span<const std::uint8_t> bytes, Millis timeout) override;
  Result<void> drain() override { return inner_->drain(); }
  Result<void> flush() override { return inner_->flush(); }
  const std::string& name() const override { return inner_->name(); }

  std::chrono::nanoseconds silence() const { return silence_; }

 private:
  std::unique_ptr<Transport> inner_;
  std::chrono::nanoseconds silence_;
  SilenceClock clock_;
  std::chrono::steady_clock::time_point last_byte_{};
};

}  // namespace tvac::drivers
