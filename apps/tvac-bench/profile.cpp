// tvac-bench profile show: a chamber profile's segments, or its set points sampled in time.

#include <cmath>
#include <cstdio>
#include <iostream>

#include "apps/tvac-bench/shared.h"
#include "common/number_text.h"
#include "profiles/profile_file.h"

namespace tvac::apps {
namespace {

std::string builtinList() {
  std::string s;
  for (const auto& b : profiles::builtinProfiles()) s += "  " + b;
  return s;
}

void printCsv(const profiles::Profile& profile, double step) {
  std::cout << "t_s,segment,temperature_c,pressure_kpa\n";
  for (const auto& [t, sp] : profiles::sampleNominal(profile, step)) {
    std::cout << fixedText(t, 3) << "," << sp.segment << "," << fixedText(sp.temperature_c, 3)
              << "," << fixedText(sp.pressure_kpa, 3) << "\n";
  }
}

void printSegments(const profiles::Profile& profile) {
  std::cout << profile.name << (profile.description.empty() ? "" : ": " + profile.description)
            << "\nstart: " << profile.start_temperature_c << " °C, " << profile.start_pressure_kpa
            << " kPa\n\n  #  type             name                 T °C    p kPa   duration s  "
               "note\n";
  double t = 0.0;
  for (std::size_t i = 0; i < profile.segments.size(); ++i) {
    const auto& s = profile.segments[i];
    std::string note;
    if (s.kind == profiles::SegmentKind::kGuaranteedSoak)
      note = "timer runs within +-" + fixedText(s.band_c, 1) + " °C";
    if (s.kind == profiles::SegmentKind::kHold) note = "waits for the operator";
    if (s.kind == profiles::SegmentKind::kRamp) {
      const double prev_t = i ? profile.segments[i - 1].temperature_c : profile.start_temperature_c;
      const double prev_p = i ? profile.segments[i - 1].pressure_kpa : profile.start_pressure_kpa;
      note = fixedText(std::abs(s.temperature_c - prev_t) / s.duration_s * 60.0, 1) + " °C/min, " +
             fixedText(std::abs(s.pressure_kpa - prev_p) / s.duration_s * 60.0, 1) + " kPa/min";
    }
    std::printf("%3zu  %-16s %-18s %7.1f  %7.1f  %11.0f  %s\n", i,
                profiles::segmentKindName(s.kind), s.name.c_str(), s.temperature_c, s.pressure_kpa,
                s.duration_s, note.c_str());
    t += s.duration_s;
  }
  std::cout << "\ntotal: " << fixedText(t, 0) << " s (" << fixedText(t / 60.0, 1)
            << " min) if every guaranteed soak is met at once\n";
  for (const auto& d : profile.disturbances) {
    std::cout << "disturbance: "
              << (d.kind == profiles::DisturbanceKind::kHeaterPower ? "heater forced to "
                                                                    : "unmodelled heat ")
              << d.power_w << " W" << (d.node.empty() ? "" : " into " + d.node) << " from "
              << d.start_s << " s for " << d.duration_s << " s\n";
  }
}

}  // namespace

Command profileCommand() {
  return {{"profile"},
          "show a chamber profile (segments, total time, or sampled as CSV)",
          "Chamber profiles (docs/formats.md). Built-in profiles:" + builtinList(),
          nullptr,
          nullptr};
}

Command profileShowCommand() {
  return {
      {"profile", "show"},
      "print a profile's segments and total time, or its set points as CSV",
      "Prints a chamber profile's segments and total time, or with --csv its set points\n"
      "sampled in time (guaranteed soaks taken as met at once). PROFILE is a file or one of:\n" +
          builtinList(),
      [](Options& o) {
        o.positional("PROFILE", "a profile file or builtin:NAME");
        o.flag("csv", "print t_s,segment,temperature_c,pressure_kpa sampled every --step");
        o.option("step", "S", "sampling step for --csv, s (default 1)");
      },
      [](const Options& args) {
        const auto profile = profiles::loadProfile(args.positional(0));
        if (!args.flag("csv")) {
          printSegments(profile);
          return cli::kExitOk;
        }
        const double step = args.number("step", 1.0, Range{1e-3, 86400.0, "s"});
        // A bound on the output, not only on the step: at most a million rows.
        if (const double rows = profile.nominalDuration_s() / step; rows > kMaxRows) {
          args.fail("--step " + shortText(step) + " s would print " + shortText(rows) +
                    " rows; at most " + shortText(kMaxRows) + ": use a step of at least " +
                    shortText(profile.nominalDuration_s() / kMaxRows) + " s");
        }
        printCsv(profile, step);
        return cli::kExitOk;
      }};
}

}  // namespace tvac::apps
