#include "analysis/soak_offsets.h"

#include "record/reader.h"

namespace tvac::analysis {

std::vector<RunSoakOffsets> recordSoakOffsets(const std::string& db_path,
                                              const estimator::ThermalModel& model,
                                              std::int64_t run_id, double pressure_exponent) {
  record::RecordReader reader(db_path);
  std::vector<RunSoakOffsets> out;
  for (const auto& run : reader.runs(false)) {
    if (run_id > 0 && run.id != run_id) continue;
    estimator::SoakOffsetMeter meter(model, pressure_exponent);
    reader.forEachSample(run.id, [&](const record::Sample& s) {
      if (s.segment != 0) return;
      const Eigen::Map<const Eigen::Vector4d> nodes(s.node_c);
      if (model.size() == 4) meter.add(s.t_s, s.heater_w, nodes, s.reference_c, s.pressure_kpa);
    });
    auto offsets = meter.result();
    if (model.size() != 4)
      offsets.problem =
          "the record holds four sensors; the model has " + std::to_string(model.size()) + " nodes";
    out.push_back({run.id, run.profile, std::move(offsets)});
  }
  if (run_id > 0 && out.empty()) (void)reader.run(run_id);  // throws, naming the run
  return out;
}

}  // namespace tvac::analysis
