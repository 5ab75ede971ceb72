#pragma once
/// The samples table's columns, one row each (docs/record.md, "samples"): the record's schema,
/// the writer, the reader, the CSV export and the lab's sync all read this table, so a new
/// column is one row here (and a migration in record/schema.cpp that adds it to older records).

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "record/types.h"

namespace tvac::record {

struct SampleColumn {
  std::string_view name;  ///< in SQL and in the CSV export
  std::string_view unit;  ///< "s", "°C", "W", "kPa", "" for counts and codes
  bool integer;           ///< a whole number (INTEGER), else a real (REAL, NULL for no value)
  bool required;          ///< NOT NULL
  int since_schema;       ///< the record schema that added it (readers of older ones get NaN)
  double (*get)(const Sample&);
  void (*set)(Sample&, double);
  std::string_view help;
};

namespace sample_columns {
template <int I>
constexpr double node(const Sample& s) {
  return s.node_c[I];
}
template <int I>
constexpr void setNode(Sample& s, double v) {
  s.node_c[I] = v;
}
}  // namespace sample_columns

/// The columns in the table's order (after run_id).
inline constexpr auto kSampleColumns = std::to_array<SampleColumn>({
    {"t_s", "s", false, true, 1, [](const Sample& s) { return s.t_s; },
     [](Sample& s, double v) { s.t_s = v; },
     "bench time of the frame's arrival, from the run's start"},
    {"segment", "", true, true, 1, [](const Sample& s) { return double(s.segment); },
     [](Sample& s, double v) { s.segment = static_cast<int>(v); }, "profile segment index"},
    {"payload_seq", "", true, true, 1, [](const Sample& s) { return double(s.payload_seq); },
     [](Sample& s, double v) { s.payload_seq = static_cast<std::uint32_t>(v); },
     "the frame's sequence number"},
    {"payload_t_ms", "ms", true, true, 1, [](const Sample& s) { return double(s.payload_t_ms); },
     [](Sample& s, double v) { s.payload_t_ms = static_cast<std::uint64_t>(v); },
     "the payload's own clock"},
    {"t0_c", "°C", false, false, 1, sample_columns::node<0>, sample_columns::setNode<0>,
     "the heater node"},
    {"t1_c", "°C", false, false, 1, sample_columns::node<1>, sample_columns::setNode<1>,
     "the mainboard"},
    {"t2_c", "°C", false, false, 1, sample_columns::node<2>, sample_columns::setNode<2>,
     "the enclosed air"},
    {"t3_c", "°C", false, false, 1, sample_columns::node<3>, sample_columns::setNode<3>,
     "the surface"},
    {"heater_w", "W", false, false, 1, [](const Sample& s) { return s.heater_w; },
     [](Sample& s, double v) { s.heater_w = v; }, "heater power"},
    {"status", "", true, false, 1, [](const Sample& s) { return double(s.status); },
     [](Sample& s, double v) { s.status = static_cast<std::uint16_t>(v); },
     "the frame's status word (docs/protocols.md)"},
    {"reference_c", "°C", false, false, 1, [](const Sample& s) { return s.reference_c; },
     [](Sample& s, double v) { s.reference_c = v; },
     "the reference thermometer (NULL while it is not fresh)"},
    {"reference_t_s", "s", false, false, 1, [](const Sample& s) { return s.reference_t_s; },
     [](Sample& s, double v) { s.reference_t_s = v; }, "when that reference reading was taken"},
    {"pressure_kpa", "kPa", false, false, 1, [](const Sample& s) { return s.pressure_kpa; },
     [](Sample& s, double v) { s.pressure_kpa = v; }, "the gauge"},
    {"pressure_t_s", "s", false, false, 1, [](const Sample& s) { return s.pressure_t_s; },
     [](Sample& s, double v) { s.pressure_t_s = v; }, "when that gauge reading was taken"},
    {"air_c", "°C", false, false, 1, [](const Sample& s) { return s.air_c; },
     [](Sample& s, double v) { s.air_c = v; }, "the chamber's air (its control loop)"},
    {"air_t_s", "s", false, false, 1, [](const Sample& s) { return s.air_t_s; },
     [](Sample& s, double v) { s.air_t_s = v; }, "when that chamber reading was taken"},
    {"air_setpoint_c", "°C", false, false, 1, [](const Sample& s) { return s.air_setpoint_c; },
     [](Sample& s, double v) { s.air_setpoint_c = v; }, "the chamber's working air set point"},
    {"pressure_setpoint_kpa", "kPa", false, false, 1,
     [](const Sample& s) { return s.pressure_setpoint_kpa; },
     [](Sample& s, double v) { s.pressure_setpoint_kpa = v; },
     "the chamber's working pressure set point"},
    {"estimate_c", "°C", false, false, 1, [](const Sample& s) { return s.estimate_c; },
     [](Sample& s, double v) { s.estimate_c = v; }, "the primary estimator's T4"},
    {"estimate_sd_c", "K", false, false, 8, [](const Sample& s) { return s.estimate_sd_c; },
     [](Sample& s, double v) { s.estimate_sd_c = v; },
     "its standard deviation (the Kalman family's; NULL for an estimator without one)"},
});

inline std::span<const SampleColumn> sampleColumns() { return kSampleColumns; }

/// "t_s, segment, ...": the columns as a list for SQL; `schema` > 0 puts NULL in place of
/// the columns newer than that schema (a reader of an older record).
std::string sampleColumnList(int schema = 0);

}  // namespace tvac::record
