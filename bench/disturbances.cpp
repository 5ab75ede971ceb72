#include "bench/disturbances.h"

#include "common/number_text.h"
#include "drivers/registry.h"

namespace tvac::bench {

Disturbances::Disturbances(const campaign::Campaign& c, const profiles::Profile& profile,
                           Link& payload, drivers::PayloadLink& device, Event event)
    : c_(c),
      profile_(profile),
      link_(payload),
      device_(device),
      event_(std::move(event)),
      entries_(profile.disturbances.size()) {}

std::string Disturbances::testLoadNode() const {
  const auto& info =
      drivers::findDriver(c_.instruments.at("payload").driver, drivers::Role::kPayload);
  const auto& names = c_.model.model.parameters().node_names;
  const int node = info.capabilities.test_load_node;
  return node >= 0 && node < static_cast<int>(names.size()) ? names[static_cast<std::size_t>(node)]
                                                            : std::string();
}

void Disturbances::tick(double t_s, bool payload_lost) {
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    const auto& d = profile_.disturbances[i];
    Entry& e = entries_[i];
    if (e.state != State::kWaiting || t_s < d.start_s) continue;
    if (t_s >= d.start_s + d.duration_s) {  // missed entirely (the payload was away)
      e.state = State::kDone;
      event_("fault",
             "disturbance at " + fixedText(d.start_s, 0) + " s not commanded: its time passed");
      continue;
    }
    const bool heat = d.kind == profiles::DisturbanceKind::kHeaterPower;
    if (!heat && d.node != testLoadNode()) {
      e.state = State::kDone;
      const auto where = testLoadNode();
      event_("fault", "heat_load on '" + d.node + "' not applied: " +
                          (where.empty() ? std::string("the payload has no test load")
                                         : "the payload's test load is on the " + where));
      continue;
    }
    if (payload_lost) continue;
    drivers::payload::Command command;
    command.kind =
        heat ? drivers::payload::Command::Kind::kHeat : drivers::payload::Command::Kind::kLoad;
    command.power_w = d.power_w;
    command.duration_s = d.start_s + d.duration_s - t_s;  // what is left of it
    e.state = State::kSent;
    link_.post(
        [this, command] { return device_.command(command); },
        [this, i, heat, command](drivers::Result<void> r, Stamp) {
          Entry& entry = entries_[i];
          if (!r) {
            ++entry.tries;
            entry.state = entry.tries >= 3 ? State::kDone : State::kWaiting;
            event_("fault", "payload command failed (" + r.error().message + ")" +
                                (entry.tries >= 3 ? ": given up" : ": tried again next tick"));
            return;
          }
          entry.state = State::kDone;
          event_("disturbance",
                 std::string(heat ? "heater held at " : "test load on the mainboard at ") +
                     fixedText(command.power_w, 2) + " W for " + fixedText(command.duration_s, 0) +
                     " s" +
                     (heat ? " (reported: a known input)" : " (not reported: unknown heat)"));
        });
  }
}

}  // namespace tvac::bench
