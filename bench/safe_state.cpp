#include "bench/safe_state.h"

#include <algorithm>
#include <cmath>

#include "common/number_text.h"

namespace tvac::bench {

SafeState::SafeState(const campaign::Campaign& c, Link& chamber, drivers::Chamber& device,
                     Clock& clock, std::function<double()> now, const std::atomic<bool>* give_up,
                     Event event)
    : c_(c),
      link_(chamber),
      device_(device),
      clock_(clock),
      now_(std::move(now)),
      give_up_(give_up),
      event_(std::move(event)) {}

std::string SafeState::attempt(std::string& readback) {
  auto& chamber = device_;
  if (link_.snapshot().state == drivers::LifecycleState::kError ||
      link_.snapshot().state == drivers::LifecycleState::kUnconfigured) {
    auto id = link_.call([&] { return chamber.reconnect(); });
    if (!id) return "not written: the chamber does not answer: " + id.error().message;
  }
  auto r = link_.call(
      [&] { return chamber.enterSafeState(c_.safe_temperature_c, c_.safe_pressure_kpa); });
  if (!r) return "not written: " + r.error().message;
  for (const auto& note : r->notes) event_("fault", "safe state: " + note);
  const bool pressure = chamber.controlsPressure();
  readback = "the chamber reads back air set point " + fixedText(r->air_setpoint_c, 2) + " °C" +
             (pressure ? ", pressure set point " + fixedText(r->pressure_setpoint_kpa, 2) + " kPa"
                       : std::string()) +
             " (" + r->mode + ")";
  auto near = [](double got, double want) { return std::abs(got - want) <= 0.051; };
  const bool air_ok = near(r->air_setpoint_c, c_.safe_temperature_c);
  const bool pressure_ok = !pressure || near(r->pressure_setpoint_kpa, c_.safe_pressure_kpa);
  if (air_ok && pressure_ok && r->controlling) return "";
  return "not confirmed: " + readback + "; wanted " + fixedText(c_.safe_temperature_c, 2) + " °C" +
         (pressure ? ", " + fixedText(c_.safe_pressure_kpa, 2) + " kPa" : std::string()) +
         " under control";
}

SafeStateResult SafeState::enter(const std::string& why) {
  event_("safe_state", why);
  SafeStateResult out;
  const double start = now_();
  double wait_s = 1.0;
  for (;;) {
    ++out.tries;
    std::string readback;
    const auto problem = attempt(readback);
    if (!readback.empty()) out.readback = readback;
    if (problem.empty()) {
      out.confirmed = true;
      event_("safe_state", readback);
      return out;
    }
    const double elapsed = now_() - start;
    const bool given_up = give_up_ && give_up_->load();
    if (given_up || elapsed + wait_s > c_.safe_state_retry_s) {
      event_("error", "SAFE STATE NOT CONFIRMED after " + std::to_string(out.tries) +
                          " tries over " + fixedText(elapsed, 0) + " s" +
                          (given_up ? " (the operator gave up)" : "") + ": " + problem);
      return out;
    }
    event_("error", "safe state " + problem + "; trying again in " + fixedText(wait_s, 0) + " s");
    clock_.sleepUntil(clock_.now_s() + wait_s);
    wait_s = std::min(2.0 * wait_s, 30.0);
  }
}

}  // namespace tvac::bench
