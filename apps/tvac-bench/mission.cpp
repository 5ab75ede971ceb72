// tvac-bench mission: a UAV mission of the paper's Table 4 with the ISA demand.

#include "profiles/mission.h"

#include <algorithm>
#include <cmath>
#include <iostream>

#include "apps/tvac-bench/shared.h"
#include "common/number_text.h"

namespace tvac::apps {

Command missionCommand() {
  return {{"mission"},
          "print a UAV mission of Table 4 with its ISA demand",
          "Prints a UAV mission of the paper's Table 4 (I or II) as CSV: altitude against\n"
          "time and the ISA temperature and pressure it demands.",
          [](Options& o) {
            o.positional("SCENARIO", "I or II");
            o.option("step", "S", "sampling step, s (default 10)");
          },
          [](const Options& args) {
            const auto& which = args.positional(0);
            profiles::MissionScenario s;
            if (which == "I" || which == "1")
              s = profiles::scenarioI();
            else if (which == "II" || which == "2")
              s = profiles::scenarioII();
            else
              args.fail("SCENARIO is I or II, got '" + which + "'");
            const double step = args.number("step", 10.0, Range{1e-3, 86400.0, "s"});
            if (s.total_s / step > kMaxRows) {
              args.fail("--step " + shortText(step) + " s would print more than " +
                        shortText(kMaxRows) + " rows: use a step of at least " +
                        shortText(s.total_s / kMaxRows) + " s");
            }
            const profiles::MissionTrajectory traj(s);
            std::cout << "# " << s.name << ": apogee " << s.apogee_m << " m at "
                      << fixedText(traj.apogeeTime_s(), 1) << " s, wings at " << s.wing_altitude_m
                      << " m, ballistic " << s.ballistic_s << " s, total " << s.total_s
                      << " s\nt_s,altitude_m,temperature_c,pressure_kpa\n";
            const auto steps = static_cast<long>(std::ceil(s.total_s / step));
            for (long k = 0; k <= steps; ++k) {
              const double t = std::min(s.total_s, static_cast<double>(k) * step);
              const auto d = traj.demand(t);
              std::cout << fixedText(t, 1) << "," << fixedText(d.altitude_m, 1) << ","
                        << fixedText(d.temperature_c, 2) << "," << fixedText(d.pressure_kpa, 3)
                        << "\n";
            }
            return cli::kExitOk;
          }};
}

}  // namespace tvac::apps
