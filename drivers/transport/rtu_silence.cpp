#include "drivers/transport/rtu_silence.h"

#include <thread>

namespace tvac::drivers {

std::chrono::nanoseconds rtuSilence(int baud) {
  using std::chrono::nanoseconds;
  if (baud > 19200 || baud <= 0) return std::chrono::microseconds(1750);
  // 3.5 characters of 11 bits: 38.5 bit times.
  return nanoseconds(static_cast<long long>(38.5e9 / static_cast<double>(baud) + 0.5));
}

SilenceClock SilenceClock::real() {
  return {[] { return std::chrono::steady_clock::now(); },
          [](std::chrono::nanoseconds d) { std::this_thread::sleep_for(d); }};
}

RtuSilenceTransport::RtuSilenceTransport(std::unique_ptr<Transport> inner, int baud,
                                         SilenceClock clock)
    : inner_(std::move(inner)), silence_(rtuSilence(baud)), clock_(std::move(clock)) {}

Result<void> RtuSilenceTransport::open() {
  auto r = inner_->open();
  if (r) last_byte_ = clock_.now();  // whatever the line carried before: wait out one interval
  return r;
}

Result<std::size_t> RtuSilenceTransport::read(std::span<std::uint8_t> buffer, Millis timeout) {
  auto r = inner_->read(buffer, timeout);
  if (r) last_byte_ = clock_.now();
  return r;
}

Result<void> RtuSilenceTransport::write(std::span<const std::uint8_t> bytes, Millis timeout) {
  const auto ready = last_byte_ + silence_;
  const auto now = clock_.now();
  if (now < ready) clock_.sleep(ready - now);
  auto r = inner_->write(bytes, timeout);
  if (r) last_byte_ = clock_.now();
  return r;
}

}  // namespace tvac::drivers
