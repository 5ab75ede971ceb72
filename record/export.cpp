#include "record/export.h"

#include <cmath>
#include <cstdio>

#include "common/input_error.h"
#include "record/sample_columns.h"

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
  // The sample columns in the record's order, then the companions' estimates, a column each
  // after the primary's (estimate_<label>_c).
  const auto companions = record.companionEstimates(run_id);
  std::string header;
  for (const auto& c : sampleColumns()) header += (header.empty() ? "" : ",") + std::string(c.name);
  for (const auto& [label, values] : companions) header += ",estimate_" + label + "_c";
  std::FILE* f = std::fopen(out_path.c_str(), "wb");
  if (!f) throw InputError(out_path, 0, "", "cannot create the CSV file");
  std::fprintf(f,
               "# tvac-export/1\n# record: %s\n# run: %lld\n# profile: %s\n# state: %s (%s)\n"
               "# started_utc: %s\n# software: %s\n"
               "# units: s, °C, W, kPa; *_t_s is when that stream's reading was taken\n%s\n",
               record.path().c_str(), static_cast<long long>(run_id), run.run.profile.c_str(),
               run.run.state.c_str(), run.run.reason.c_str(), run.run.started_utc.c_str(),
               run.software_version.c_str(), header.c_str());
  std::size_t rows = 0;
  record.forEachSample(run_id, [&](const Sample& x) {
    bool first = true;
    for (const auto& c : sampleColumns()) {
      if (!first) std::fputc(',', f);
      first = false;
      const double v = c.get(x);
      if (c.integer)
        std::fprintf(f, "%lld", static_cast<long long>(v));
      else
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
