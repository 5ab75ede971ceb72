#pragma once
/// Chamber profiles: a sequence of segments, each with a temperature and a pressure target,
/// checked against what a chamber can do. Pure data and arithmetic; files are read by
/// profile_file.h, and ProfileRunner turns a profile into set points over time.

#include <string>
#include <vector>

namespace tvac::profiles {

enum class SegmentKind {
  kRamp,            ///< set points move linearly from the previous targets to this segment's
  kSoak,            ///< set points held for duration_s
  kGuaranteedSoak,  ///< held; the step timer runs only while the air is within band_c of target
  kHold,            ///< held until the operator moves on; ends an unattended run (must be last)
};

const char* segmentKindName(SegmentKind kind);

struct Segment {
  SegmentKind kind = SegmentKind::kSoak;
  std::string name;
  double temperature_c = 0.0;  ///< target (for soaks and holds: the held value)
  double pressure_kpa = 0.0;
  double duration_s = 0.0;  ///< 0 for a hold
  double band_c = 0.0;      ///< guaranteed soak only
  int line = 0;             ///< line of the [[segment]] in its file, 0 if built in code
};

/// Limits and maximum rates of a chamber; defaults after the paper's section 4.2 apparatus.
struct ChamberCapability {
  double min_temperature_c = -40.0;
  double max_temperature_c = 85.0;
  double min_pressure_kpa = 20.0;
  double max_pressure_kpa = 105.0;
  double max_temperature_rate_c_per_min = 60.0;
  double max_pressure_rate_kpa_per_min = 100.0;
};

enum class DisturbanceKind {
  kHeaterPower,  ///< the payload heater forced to power_w (reported by the payload: a known input)
  kHeatLoad,     ///< unmodelled heat power_w into `node` (electronics, EMI): unknown to the model
};

struct Disturbance {
  DisturbanceKind kind = DisturbanceKind::kHeatLoad;
  std::string node;  ///< heat load only: the model node it heats
  double start_s = 0.0;
  double duration_s = 0.0;
  double power_w = 0.0;
  int line = 0;

  bool activeAt(double t_s) const { return t_s >= start_s && t_s < start_s + duration_s; }
};

struct Profile {
  std::string name;
  std::string description;
  double start_temperature_c = 20.0;
  double start_pressure_kpa = 100.0;
  std::vector<Segment> segments;
  std::vector<Disturbance> disturbances;
  ChamberCapability chamber;

  /// Sum of the segment durations: the run time if every guaranteed soak is met at once.
  double nominalDuration_s() const;
};

/// Set points at one instant of a run.
struct SetPoint {
  double temperature_c = 0.0;
  double pressure_kpa = 0.0;
  int segment = 0;        ///< index into Profile::segments
  bool finished = false;  ///< past the last segment, or at a hold
  bool holding = false;   ///< a guaranteed soak whose timer waits for the air
};

/// Walks a profile in time. Pure: time steps and the measured air temperature come in as
/// arguments. A guaranteed soak's timer runs only while |air - target| <= band.
class ProfileRunner {
 public:
  explicit ProfileRunner(const Profile& profile);

  /// Set points at the current time, before any advance().
  SetPoint current() const;
  /// Moves time on by dt_s with the air at air_temperature_c; returns the new set points. NaN
  /// (no fresh reading of the air) holds a guaranteed soak's timer.
  SetPoint advance(double dt_s, double air_temperature_c);
  /// Seconds spent in the current segment's timer.
  double segmentElapsed_s() const { return elapsed_s_; }

 private:
  const Profile* profile_;
  std::size_t index_ = 0;
  double elapsed_s_ = 0.0;
  bool holding_ = false;
  double startTemperature(std::size_t i) const;
  double startPressure(std::size_t i) const;
};

/// The set points a runner gives at t when the air follows perfectly (guaranteed soaks never
/// wait), sampled every step_s from 0 to the nominal duration inclusive.
std::vector<std::pair<double, SetPoint>> sampleNominal(const Profile& profile, double step_s);

}  // namespace tvac::profiles
