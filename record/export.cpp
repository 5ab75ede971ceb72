#include "record/export.h"

#include <cmath>
#include <cstdio>

#include "common/input_error.h"

namespace tvac::record {
namespace {

// A value as the export writes it: empty for no value (e.g. no reference yet).
void real(std::FILE* f, double v) {
  if (std::isfinite(v)) std::fprintf(f, "%.6g", v);
}

}  // namespace

std::size_t exportRunCsv(const RecordReader& record, std::int64_t run_id,
                         const std::string& out_path) {
  const auto run = record.run(run_id, RecordReader::header());
  // The companions' estimates, a column each after the primary's (estimate_<label>_c).
  const auto companions = record.companionEstimates(run_id);
  std::string extra;
  for (const auto& [label, values] : companions) extra += ",estimate_" + label + "_c";
  std::FILE* f = std::fopen(out_path.c_str(), "wb");
  if (!f) throw InputError(out_path, 0, "", "cannot create the CSV file");
  std::fprintf(f,
               "# tvac-export/1\n# record: %s\n# run: %lld\n# profile: %s\n# state: %s (%s)\n"
               "# started_utc: %s\n# software: %s\n"
               "# units: s, °C, W, kPa; *_t_s is when that stream's reading was taken\n"
               "t_s,segment,payload_seq,payload_t_ms,t0_c,t1_c,t2_c,t3_c,heater_w,status,"
               "reference_c,reference_t_s,pressure_kpa,pressure_t_s,air_c,air_t_s,"
               "air_setpoint_c,pressure_setpoint_kpa,estimate_c%s\n",
               record.path().c_str(), static_cast<long long>(run_id), run.run.profile.c_str(),
               run.run.state.c_str(), run.run.reason.c_str(), run.run.started_utc.c_str(),
               run.software_version.c_str(), extra.c_str());
  std::size_t rows = 0;
  record.forEachSample(run_id, [&](const Sample& x) {
    real(f, x.t_s);
    std::fprintf(f, ",%d,%u,%llu", x.segment, x.payload_seq,
                 static_cast<unsigned long long>(x.payload_t_ms));
    for (double v : x.node_c) std::fputc(',', f), real(f, v);
    std::fputc(',', f), real(f, x.heater_w);
    std::fprintf(f, ",%u", static_cast<unsigned>(x.status));
    for (double v : {x.reference_c, x.reference_t_s, x.pressure_kpa, x.pressure_t_s, x.air_c,
                     x.air_t_s, x.air_setpoint_c, x.pressure_setpoint_kpa, x.estimate_c}) {
      std::fputc(',', f);
      real(f, v);
    }
    for (const auto& [label, values] : companions) {
      std::fputc(',', f);
      if (rows < values.size() && values[rows].first == x.t_s) real(f, values[rows].second);
    }
    std::fputc('\n', f);
    ++rows;
  });
  const bool bad = std::ferror(f) != 0;
  if (std::fclose(f) != 0 || bad) throw InputError(out_path, 0, "", "writing the CSV failed");
  return rows;
}

}  // namespace tvac::record
